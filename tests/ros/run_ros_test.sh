#!/usr/bin/env bash
# One closed-loop ROS test (ctest wraps it): scripts/ros-sim on a private roscore port, then
# check_run.py on the bag. closed_loop also runs the same scenario in-process (frdac experiment) and
# compares the safety metric.
#   run_ros_test.sh closed_loop|faults|teleop PORT BUILD_DIR
set -euo pipefail
mode="$1" port="$2" build="$3"
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="$build/tests/ros/$mode"
rm -rf "$out"
mkdir -p "$out"
t0=$(date +%s)
case "$mode" in
  closed_loop)
    # Like for like: the same study config (the fixed margin, tests/ros/fixed-margin.yaml) in ROS and in-process.
    bash "$root/scripts/ros-sim" --port "$port" --duration 32 --out "$out" --bag "$out/run.bag" --build-dir "$build" \
      --config "$here/fixed-margin.yaml"
    t1=$(date +%s)
    "$build/apps/frdac/frdac" experiment --config "$here/fixed-margin.yaml" --scenario dynamic-fast --method ours --runs 1 \
      --jobs 1 --no-report --out "$out/inprocess" > "$out/inprocess.json" 2> "$out/inprocess.log"
    t2=$(date +%s)
    echo "ros test: ros-sim $((t1 - t0)) s, in-process run $((t2 - t1)) s" >&2
    /usr/bin/python3 "$here/check_run.py" closed_loop --bag "$out/run.bag" --summary "$out/sim_summary.json" --stats "$out/frdac_node_stats.json" \
      --inprocess "$out/inprocess/summary.json" --tolerance-mm 2.1 | tee "$out/check.json"
    ;;
  faults)
    bash "$root/scripts/ros-sim" --port "$port" --duration 36 --out "$out" --bag "$out/run.bag" --build-dir "$build" \
      --camera-blackout 5:7.5 --restart-psm 11:1 --bad-clouds 9
    /usr/bin/python3 "$here/check_run.py" faults --bag "$out/run.bag" --summary "$out/sim_summary.json" --stats "$out/frdac_node_stats.json" \
      --node-log "$out/frdac_node.log" | tee "$out/check.json"
    ;;
  teleop)
    bash "$root/scripts/ros-sim" --teleop --port "$port" --duration 30 --out "$out" --bag "$out/run.bag" --build-dir "$build"
    /usr/bin/python3 "$here/check_run.py" teleop --bag "$out/run.bag" --summary "$out/sim_summary.json" \
      --stats "$out/frdac_node_stats.json" --mtm-stats "$out/mock_mtm_stats.json" | tee "$out/check.json"
    ;;
  *) echo "unknown mode $mode" >&2; exit 2 ;;
esac
echo "ros test $mode: $(( $(date +%s) - t0 )) s" >&2

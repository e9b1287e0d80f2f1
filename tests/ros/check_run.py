#!/usr/bin/python3
"""Checks a recorded scripts/ros-sim run (rostest-style assertions, wrapped in ctest).

  check_run.py closed_loop --bag B --summary S [--inprocess SUMMARY_JSON] [--tolerance-mm T]
  check_run.py faults      --bag B --summary S --blackout FROM:TO --restart-psm AT
  check_run.py teleop      --bag B --summary S --mtm-stats MOCK_MTM_STATS_JSON

Reads the bag with Debian's python3-rosbag (message classes are generated from the definitions
stored in the bag, so crtk_msgs needs no Python module). Prints the measured figures as one JSON
object on stdout and exits 1 with the list of failed checks.
"""
import argparse
import json
import math
import re
import sys

import numpy as np
import rosbag

FAILS = []
FIG = {}


def check(cond, what):
    if not cond:
        FAILS.append(what)
    return cond


def stamp(m):
    return m.header.stamp.to_sec()


def parse_status(text):
    return {k: v for k, v in re.findall(r"(\w+)=(\S+)", text)}


def rate(times):
    if len(times) < 2:
        return 0.0
    return (len(times) - 1) / (times[-1] - times[0])


def gaps(times, min_gap):
    """(start, end) of every interval between consecutive times longer than min_gap."""
    t = np.asarray(times)
    if t.size < 2:
        return []
    d = np.diff(t)
    return [(t[i], t[i + 1]) for i in np.nonzero(d > min_gap)[0]]


def load(bag_path):
    topics = {}
    status = []
    markers = []
    with rosbag.Bag(bag_path) as bag:
        info = bag.get_type_and_topic_info().topics
        FIG["bag_topics"] = {k: v.message_count for k, v in info.items()}
        for topic, msg, t in bag.read_messages():
            if topic == "/frdac/status":
                status.append((t.to_sec(), parse_status(msg.data)))
            elif topic == "/frdac/markers":
                markers.append((t.to_sec(), msg))
            elif topic in ("/PSM1/servo_cp", "/PSM1/measured_cp", "/PSM1/setpoint_cp"):
                p = msg.pose.position
                topics.setdefault(topic, []).append((stamp(msg), p.x, p.y, p.z))
            elif topic == "/frdac/wrench":
                f = msg.wrench.force
                topics.setdefault(topic, []).append((stamp(msg), f.x, f.y, f.z, msg.header.frame_id))
            elif topic == "/camera/depth/points":
                topics.setdefault(topic, []).append((stamp(msg), msg.width * msg.height, msg.header.frame_id))
            elif topic == "/sim/true_clearance":
                topics.setdefault(topic, []).append((t.to_sec(), msg.data))
            elif topic == "/PSM1/operating_state":
                topics.setdefault(topic, []).append((stamp(msg), msg.state, msg.is_homed))
            elif topic == "/MTMR/body/servo_cf":
                f = msg.wrench.force
                topics.setdefault(topic, []).append((stamp(msg), f.x, f.y, f.z, msg.header.frame_id))
            elif topic in ("/MTMR/measured_cp", "/frdac/target_mtm"):
                topics.setdefault(topic, []).append((stamp(msg),))
    return topics, status, markers


def times(topics, name):
    return [r[0] for r in topics.get(name, [])]


def check_common(topics, status, markers, summary, injected=False):
    for name in ("/PSM1/servo_cp", "/PSM1/measured_cp", "/PSM1/setpoint_cp", "/PSM1/operating_state",
                 "/frdac/wrench", "/frdac/status", "/frdac/markers", "/camera/depth/points", "/sim/true_clearance"):
        check(FIG["bag_topics"].get(name, 0) > 0, f"the bag records {name}")
    w = topics.get("/frdac/wrench", [])
    check(all(all(math.isfinite(x) for x in r[1:4]) for r in w), "every wrench is finite")
    check(all(r[4] == "PSM1_base" for r in w), "wrenches are in frame PSM1_base")
    fmax = max((math.sqrt(r[1] ** 2 + r[2] ** 2 + r[3] ** 2) for r in w), default=0.0)
    FIG["max_wrench_n"] = fmax
    check(fmax > 0.0, "a constraint force was published (the constraint engaged)")
    clouds = topics.get("/camera/depth/points", [])
    if injected:  # the faults run adds six malformed clouds (100 points each) of its own
        clouds = [r for r in clouds if r[1] > 100]
    check(all(r[2] == "camera_depth_optical_frame" for r in clouds), "the simulated camera's clouds are in the camera optical frame")
    check(all(r[1] > 1000 for r in clouds), "every simulated cloud has > 1000 points")
    check(summary["truth_evaluations"] > 1000, "the true clearance was evaluated > 1000 times")
    check_markers(topics, markers)


def check_markers(topics, markers):
    """Message contents of the four markers (no screenshot)."""
    mesh, tools, pairs, arrows = [], [], [], []
    for t, arr in markers:
        by_ns = {m.ns: m for m in arr.markers}
        for m in arr.markers:
            check(m.header.frame_id == "PSM1_base", "markers are in PSM1_base")
            if m.action == 0:
                check(m.color.a > 0, f"marker {m.ns} is visible (alpha > 0)")
        if "frdac/mesh" in by_ns:
            mesh.append((t, by_ns["frdac/mesh"]))
        m = by_ns.get("frdac/tool")
        if m is not None and m.action == 0:
            tools.append((t, m))
        m = by_ns.get("frdac/closest_pair")
        if m is not None and m.action == 0:
            pairs.append((t, m, by_ns.get("frdac/force")))
    FIG["markers"] = {"mesh": len(mesh), "tool": len(tools), "closest_pair": len(pairs),
                      "force_arrow": sum(1 for p in pairs if p[2] is not None and p[2].action == 0)}
    if not check(mesh, "a registered-mesh marker was published"):
        return
    for _, m in mesh:
        check(m.type == 11, "the mesh marker is a TRIANGLE_LIST")
        check(len(m.points) % 3 == 0 and len(m.points) >= 3000, "the mesh marker has >= 1000 whole triangles")
    verts = np.array([[p.x, p.y, p.z] for p in mesh[-1][1].points])
    check(np.isfinite(verts).all(), "mesh marker points are finite")
    check(np.linalg.norm(verts, axis=1).max() < 0.6, "the registered mesh is in the workspace of R (< 0.6 m from the RCM)")
    # Tool: the CTG cylinder next to the measured tip (its centre is tip + half its length).
    meas = np.array([r[:4] for r in topics.get("/PSM1/measured_cp", [])])
    if check(tools, "tool markers were published") and meas.size:
        errs = []
        for t, m in tools[:: max(1, len(tools) // 50)]:
            check(m.type == 3, "the tool marker is a CYLINDER")
            check(abs(m.scale.x - 0.010) < 1e-9 and abs(m.scale.z - 0.010) < 1e-9, "the tool cylinder is the 5 mm x 10 mm CTG")
            i = min(np.searchsorted(meas[:, 0], t), len(meas) - 1)
            c = np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])
            errs.append(np.linalg.norm(c - meas[i, 1:4]))
        FIG["tool_marker_to_tip_mm_median"] = float(np.median(errs) * 1e3)
        check(np.median(errs) < 0.010, "the tool marker is at the measured tip")
    # Closest pair: the tissue point lies on the registered mesh; the arrow starts at the tool point.
    if check(pairs, "closest-pair markers were published"):
        dists, lengths = [], []
        for t, m, arrow in pairs[:: max(1, len(pairs) // 100)]:
            check(m.type == 5 and len(m.points) == 2, "the closest pair is a 2-point LINE_LIST")
            a = np.array([m.points[0].x, m.points[0].y, m.points[0].z])
            b = np.array([m.points[1].x, m.points[1].y, m.points[1].z])
            lengths.append(np.linalg.norm(a - b))
            dists.append(np.min(np.linalg.norm(verts - b, axis=1)))
            if arrow is not None and arrow.action == 0:
                check(arrow.type == 0 and len(arrow.points) == 2, "the force is a 2-point ARROW")
                s = arrow.points[0]
                check(abs(s.x - a[0]) + abs(s.y - a[1]) + abs(s.z - a[2]) < 1e-9, "the force arrow starts at the tool's closest point")
        FIG["closest_pair_tissue_to_mesh_vertex_mm_median"] = float(np.median(dists) * 1e3)
        FIG["closest_pair_length_mm_min"] = float(np.min(lengths) * 1e3)
        FIG["closest_pair_length_mm_max"] = float(np.max(lengths) * 1e3)
        check(np.median(dists) < 0.006, "closest tissue points lie on the registered mesh (nearest display vertex < 6 mm)")
        # The query reaches d_safe + m(t) + the 20 mm query margin; m(t) above its 15 mm maximum is a
        # fault (the supervisor holds), so a pair is at most 45 mm long while the bound is valid. Under
        # load (frames late, the bound's motion term grows with the model's age) pairs beyond 40 mm occur.
        check(np.max(lengths) < 0.046, "closest pairs are within the query range (d_safe + max bound + margin)")
    check(FIG["markers"]["force_arrow"] > 0, "a force arrow was published")


def window_of_run(status):
    """Bag times of the first status with a model and of the first with the trajectory finished."""
    t_model = next((t for t, s in status if int(s.get("model", 0)) > 0), None)
    t_done = next((t for t, s in status if s.get("finished") == "1"), None)
    return t_model, t_done


def closed_loop(args, topics, status, markers, summary):
    check_common(topics, status, markers, summary)
    t_model, t_done = window_of_run(status)
    FIG["first_model_s"] = t_model
    FIG["finished_s"] = t_done
    check(t_model is not None, "a model was registered")
    check(t_done is not None, "the reference trajectory was completed")
    # The supervisor may hold or stop briefly when the machine is overloaded (frames delivered late):
    # that is its job and is reported, not failed; completion, rates and safety are asserted.
    in_run = [s for t, s in status if t_model is not None and t_model <= t <= (t_done or t)]
    FIG["status_in_run"] = {k: sum(1 for s in in_run if s.get("safety") == k) for k in ("nominal", "holding", "retreat", "stopped")}
    # Rates, as configured: servo_cp at the haptic rate (1 kHz; asserted >= 500 Hz), the
    # PSM at 1 kHz, wrench 100 Hz, status 10 Hz, camera 10 Hz less the frames sim_camera dropped
    # because rendering fell behind the wall clock (an overloaded machine; reported, and at most half).
    servo = times(topics, "/PSM1/servo_cp")
    if t_done is not None:
        servo_run = [t for t in servo if t <= t_done]
    else:
        servo_run = servo
    FIG["servo_cp_hz"] = rate(servo_run)
    FIG["servo_cp_messages"] = len(servo)
    g = np.diff(servo_run) if len(servo_run) > 1 else np.array([0.0])
    FIG["servo_cp_gap_ms_p99"] = float(np.percentile(g, 99) * 1e3)
    FIG["servo_cp_gap_ms_max"] = float(g.max() * 1e3)
    check(FIG["servo_cp_hz"] >= 500.0, f"servo_cp streams at >= 500 Hz (measured {FIG['servo_cp_hz']:.1f} Hz)")
    dropped = int(summary.get("frames_dropped", 0))
    kept = 1.0 - dropped / max(1, dropped + int(summary.get("frames_captured", 0)))
    FIG["camera_frames_dropped_behind_clock"] = dropped
    check(kept >= 0.5, f"sim_camera kept up with the wall clock for at least half its frames ({100 * kept:.0f} %)")
    for name, want, lo, hi in (("/PSM1/measured_cp", 1000.0, 0.8, 1.1), ("/PSM1/setpoint_cp", 1000.0, 0.8, 1.1),
                               ("/frdac/wrench", 100.0, 0.8, 1.2), ("/camera/depth/points", 10.0 * kept, 0.85, 1.15)):
        r = rate(times(topics, name))
        FIG[name + "_hz"] = r
        check(lo * want <= r <= hi * want, f"{name} at {want:g} Hz (measured {r:.1f} Hz)")
    st = [t for t, _ in status]
    FIG["/frdac/status_hz"] = rate(st)
    check(0.8 * 10 <= rate(st) <= 1.2 * 10, f"/frdac/status at 10 Hz (measured {rate(st):.1f} Hz)")
    # Safety against the simulator's true surface, over the run (first model -> finished), as frdac::study measures it.
    clear = topics.get("/sim/true_clearance", [])
    if t_model is not None and t_done is not None:
        run = [c for t, c in clear if t_model <= t <= t_done]
    else:
        run = [c for _, c in clear]
    d_safe = summary["d_safe_m"]
    below = sum(1 for c in run if c < d_safe)
    FIG["true_clearance_evaluations_in_run"] = len(run)
    FIG["min_true_clearance_mm"] = min(run) * 1e3 if run else None
    FIG["ticks_below_d_safe"] = below
    FIG["sim_summary"] = summary
    check(len(run) > 5000, "the true clearance was sampled through the run (> 5000 samples)")
    check(below == 0, f"no sample of the true clearance below d_safe = {d_safe * 1e3:.1f} mm ({below} were)")
    check(summary["ticks_below_d_safe"] == 0, "sim_camera counted no true clearance below d_safe over the whole run")
    if args.inprocess:
        with open(args.inprocess) as f:
            s = json.load(f)
        sc = s["scenarios"]["dynamic-fast"]["ours"] if "scenarios" in s else s
        ip_min = sc["per_run"]["min_clearance_true_mm"][0]
        ip_viol = sc["per_run"]["violations_true_surface"][0]
        FIG["inprocess_min_true_clearance_mm"] = ip_min
        FIG["inprocess_violations_true_surface"] = ip_viol
        check(ip_viol == 0, "the in-process run has no true-surface violation either")
        if run:
            diff = abs(min(run) * 1e3 - ip_min)
            FIG["min_true_clearance_diff_mm"] = diff
            check(diff <= args.tolerance_mm,
                  f"the ROS run's minimum true clearance matches the in-process run's within {args.tolerance_mm} mm "
                  f"(ROS {min(run) * 1e3:.2f} mm, in-process {ip_min:.2f} mm)")


def faults(args, topics, status, markers, summary):
    check_common(topics, status, markers, summary, injected=bool(args.node_log))
    servo = times(topics, "/PSM1/servo_cp")
    clouds = [r[0] for r in topics.get("/camera/depth/points", []) if r[1] > 100]  # the simulated camera's
    meas = times(topics, "/PSM1/measured_cp")
    w = topics.get("/frdac/wrench", [])
    # 1. The camera blackout: a gap in the cloud stamps; the node first holds (constraint on the last
    #    good model), then stops streaming servo_cp and zeroes the wrench; it resumes after the blackout.
    cg = gaps(clouds, 1.5)
    FIG["cloud_gaps_s"] = [(round(a, 3), round(b, 3)) for a, b in cg]
    if check(len(cg) == 1, "exactly one camera blackout in the cloud stream"):
        a, b = cg[0]
        sg = [(x, y) for x, y in gaps(servo, 0.3) if x < b + 1.0 and y > a]
        FIG["servo_gap_in_blackout_s"] = [(round(x - a, 3), round(y - b, 3)) for x, y in sg]
        if check(sg, "servo_cp stopped during the camera blackout"):
            x, y = sg[0]
            check(x - a > 0.3, "the node held the last good model before stopping (servo_cp went on > 0.3 s after the last frame)")
            check(x - a < 1.6, "servo_cp stopped within 1.6 s of the last frame (supervisor: hold 0.35 s + 1 s)")
            check(y > b, "servo_cp resumed after the blackout")
            check(y - b < 3.0, "servo_cp resumed within 3 s of the first new frame")
            inside = [r for r in w if x + 0.02 < r[0] < y - 0.02]
            check(inside and all(r[1] == 0 and r[2] == 0 and r[3] == 0 for r in inside),
                  "the wrench is zero while stopped")
    # 2. The restarted mock PSM: a gap in measured_cp; no servo_cp while the arm is gone; servo_cp
    #    resumes after the new arm reports ENABLED.
    mg = gaps(meas, 0.5)
    FIG["measured_gaps_s"] = [(round(a, 3), round(b, 3)) for a, b in mg]
    if check(len(mg) == 1, "exactly one gap in measured_cp (the PSM restart)"):
        a, b = mg[0]
        states = topics.get("/PSM1/operating_state", [])
        enabled = [s[0] for s in states if s[1] == "ENABLED" and s[2]]
        if check(len(enabled) >= 2 and enabled[-1] > a, "the new arm announced ENABLED and homed (latched operating_state)"):
            t_new = enabled[-1]  # the new arm's state event, stamped before it publishes any pose
            FIG["psm_restart_s"] = {"last_old_measured": a, "new_arm_state": t_new, "first_new_measured_in_bag": b}
            during = [t for t in servo if a + 0.15 < t < t_new]
            check(not during, "no servo_cp from 0.15 s after the arm disappeared until the new arm's operating_state")
            inside = [r for r in w if a + 0.15 < r[0] < t_new]
            check(inside and all(r[1] == 0 and r[2] == 0 and r[3] == 0 for r in inside), "the wrench is zero while the arm is gone")
            after = [t for t in servo if t > t_new]
            check(after and after[0] - t_new < 2.0, "servo_cp resumed within 2 s of the new arm's operating_state")
        tgt_before = max((int(s["target"]) for t, s in status if t < a), default=0)
        tgt_after = max((int(s["target"]) for t, s in status if t > b), default=0)
        FIG["target_before_restart"] = tgt_before
        FIG["target_after_restart"] = tgt_after
        check(tgt_after > tgt_before, "the trajectory went on after the restart")
    clear = [c for _, c in topics.get("/sim/true_clearance", [])]
    FIG["min_true_clearance_mm"] = min(clear) * 1e3 if clear else None
    check(clear and min(clear) > 0.0, "the tool never touched the true surface")
    # 3. Malformed clouds: each dropped with a logged reason, counted, the node alive and commanding after.
    if args.node_log:
        rejected = max((int(s.get("clouds_rejected", 0)) for _, s in status), default=0)
        FIG["clouds_rejected"] = rejected
        check(rejected >= 5, f"the malformed clouds were rejected and counted ({rejected} of 6)")
        log = open(args.node_log, errors="replace").read()
        for kind in ("missing_field", "bad_datatype", "bad_layout", "too_few_points", "wrong_frame"):
            check(f"cloud dropped: {kind}" in log, f"frdac_node logged 'cloud dropped: {kind}'")
        check("frdac_node" in log and "Segmentation" not in log and "terminate called" not in log, "frdac_node did not crash")


def teleop(args, topics, status, markers, summary):
    """Teleoperation: the MTM drives the PSM through frdac_node, the constraint is rendered on
    /MTMR/body/servo_cf at the loop rate (>= 500 Hz asserted over ROS), zero before the first model,
    the operator's port stays passive, and the true surface stays clear of d_safe."""
    for name in ("/MTMR/measured_cp", "/MTMR/body/servo_cf", "/frdac/target_mtm", "/PSM1/servo_cp", "/sim/true_clearance"):
        check(FIG["bag_topics"].get(name, 0) > 0, f"the bag records {name}")
    t_model, t_done = window_of_run(status)
    FIG["first_model_s"] = t_model
    FIG["finished_s"] = t_done
    check(t_model is not None, "a model was registered")
    check(t_done is not None, "the operator completed the reference trajectory through the MTM")
    cf = topics.get("/MTMR/body/servo_cf", [])
    check(all(all(math.isfinite(x) for x in r[1:4]) for r in cf), "every servo_cf is finite")
    check(all(r[4] == "MTMR_base" for r in cf), "servo_cf is in the MTM frame MTMR_base")
    end = t_done if t_done is not None else (cf[-1][0] if cf else 0.0)
    run = [r for r in cf if t_model is not None and t_model <= r[0] <= end]
    FIG["servo_cf_hz"] = rate([r[0] for r in run])
    FIG["servo_cf_messages"] = len(cf)
    check(FIG["servo_cf_hz"] >= 500.0, f"servo_cf streams at >= 500 Hz (measured {FIG['servo_cf_hz']:.1f} Hz)")
    mags = [math.sqrt(r[1] ** 2 + r[2] ** 2 + r[3] ** 2) for r in cf]
    FIG["max_servo_cf_n"] = max(mags, default=0.0)
    check(FIG["max_servo_cf_n"] > 0.0, "a constraint force reached the hand")
    before = [m for r, m in zip(cf, mags) if t_model is None or r[0] < t_model - 0.05]
    check(all(m == 0.0 for m in before), "zero force on the hand before the first model")
    FIG["mtm_measured_hz"] = rate(times(topics, "/MTMR/measured_cp"))
    check(FIG["mtm_measured_hz"] >= 500.0, f"mock_mtm publishes measured_cp at >= 500 Hz ({FIG['mtm_measured_hz']:.1f} Hz)")
    try:
        with open(args.mtm_stats) as f:
            ms = json.load(f)
        FIG["mock_mtm_stats"] = ms
        check(ms["mtm_port_max_prefix_energy_J"] <= 1e-9,
              f"passive at the MTM port (max prefix energy {ms['mtm_port_max_prefix_energy_J']:.3e} J)")
        check(ms["servo_cf_rejected"] == 0, "mock_mtm rejected no servo_cf")
    except (OSError, KeyError, ValueError) as e:
        check(False, f"mock_mtm wrote its statistics at exit ({e})")
    clear = topics.get("/sim/true_clearance", [])
    run_c = [c for t, c in clear if t_model is not None and t_model <= t <= end]
    d_safe = summary["d_safe_m"]
    FIG["min_true_clearance_mm"] = min(run_c) * 1e3 if run_c else None
    FIG["ticks_below_d_safe"] = sum(1 for c in run_c if c < d_safe)
    check(len(run_c) > 2000, "the true clearance was sampled through the run (> 2000 samples)")
    check(FIG["ticks_below_d_safe"] == 0, f"no true clearance below d_safe = {d_safe * 1e3:.1f} mm in the run")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["closed_loop", "faults", "teleop"])
    ap.add_argument("--bag", required=True)
    ap.add_argument("--summary", required=True)
    ap.add_argument("--inprocess")
    ap.add_argument("--stats", help="frdac_node's exit statistics (JSON), reported")
    ap.add_argument("--node-log", help="frdac_node's log (faults: the malformed clouds' errors)")
    ap.add_argument("--tolerance-mm", type=float, default=1.5)
    ap.add_argument("--mtm-stats", help="mock_mtm's exit statistics (teleop)")
    args = ap.parse_args()
    with open(args.summary) as f:
        summary = json.load(f)
    if args.stats:
        try:
            with open(args.stats) as f:
                FIG["frdac_node_stats"] = json.load(f)
        except OSError as e:
            check(False, f"frdac_node wrote its statistics at exit ({e})")
    topics, status, markers = load(args.bag)
    {"closed_loop": closed_loop, "faults": faults, "teleop": teleop}[args.mode](args, topics, status, markers, summary)
    FIG["failed"] = FAILS
    print(json.dumps(FIG, indent=1, default=str))
    if FAILS:
        print("FAILED:\n  " + "\n  ".join(FAILS), file=sys.stderr)
        sys.exit(1)
    print("all checks passed", file=sys.stderr)


if __name__ == "__main__":
    main()

"""scripts/study-diff: the check of a behaviour-preserving change (docs/experiment.md) passes two
studies that differ only in wall-clock fields and fails on any other difference."""
import json
import os
import subprocess
import sys

import pytest

SCRIPT = os.path.join(os.environ.get("FRDAC_SOURCE_DIR", ""), "scripts", "study-diff")


def make_study(root, name, d_traj=0.021, reg_ms=1.5, wall=0.5, tip="0.1"):
    d = root / name
    (d / "runs" / "static" / "ours").mkdir(parents=True)
    summary = {"scenarios": {"static": {"ours": {"d_traj_mm": d_traj * 1e3, "registration_ms_mean": reg_ms,
                                                 "frequency_hz": 1000.0 / reg_ms, "per_run": {"d_traj_mm": [d_traj * 1e3]}}}},
               "costs": {"ours": {"ac_eval_ms_p99": reg_ms}}}
    (d / "summary.json").write_text(json.dumps(summary))
    (d / "runs" / "static" / "ours" / "run1.csv").write_text(
        f"t_s,wall_s,tip_x_m,tick_cost_us\n0.001,{wall},{tip},{reg_ms * 7}\n")
    return str(d)


def diff(a, b):
    if not os.path.isfile(SCRIPT):
        pytest.skip("FRDAC_SOURCE_DIR is not set")
    return subprocess.run([sys.executable, SCRIPT, a, b], capture_output=True, text=True)


def test_wall_clock_differences_pass(tmp_path):
    a = make_study(tmp_path, "a")
    b = make_study(tmp_path, "b", reg_ms=2.5, wall=0.9)
    p = diff(a, b)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "0 difference(s)" in p.stderr


@pytest.mark.parametrize("change", [{"d_traj": 0.022}, {"tip": "0.1000001"}])
def test_a_result_difference_fails_and_is_named(tmp_path, change):
    a = make_study(tmp_path, "a")
    b = make_study(tmp_path, "b", **change)
    p = diff(a, b)
    assert p.returncode == 1
    assert ("d_traj_mm" in p.stdout) or ("tip_x_m" in p.stdout), p.stdout


def test_a_missing_run_fails_and_unreadable_input_is_refused(tmp_path):
    a = make_study(tmp_path, "a")
    b = make_study(tmp_path, "b")
    os.remove(os.path.join(b, "runs", "static", "ours", "run1.csv"))
    assert diff(a, b).returncode == 1
    assert diff(a, str(tmp_path / "nowhere")).returncode == 2

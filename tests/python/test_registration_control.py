"""frdac.registration and frdac.control: the registration recovers a known similarity with the
interface's keys, failures are statuses and bad arrays ValueError; the controller stays passive
on random input and its ledger is the C++ one; the virtual surgeon steps as Algorithm 1."""
import numpy as np
import pytest

import frdac

KEYS = {"ok", "status", "reason", "T_target_source", "scale", "rotation_quat_wxyz", "translation_m",
        "correspondences", "inliers", "fitness", "rmse_m", "timing_ms", "parameters"}


def rot_z(a):
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])


@pytest.mark.parametrize("s, scale", [(1.0, False), (1.1, True)])
def test_register_recovers_a_similarity(phantom, s, scale):
    V, _, _ = phantom
    R, t = rot_z(0.3), np.array([0.01, -0.02, 0.25])
    target = (s * (R @ V.T)).T + t
    out = frdac.registration.register(V, target, scale=scale)
    assert KEYS <= set(out) and set(out["timing_ms"]) >= {"normals", "fpfh", "matching", "solve", "refine"}
    assert out["ok"], out["reason"]
    T = np.asarray(out["T_target_source"])
    assert T.shape == (4, 4) and np.array_equal(T[3], [0, 0, 0, 1])
    sR = T[:3, :3]
    s_est = np.cbrt(np.linalg.det(sR))
    angle = np.degrees(np.arccos(np.clip((np.trace(sR / s_est @ R.T) - 1) / 2, -1, 1)))
    assert angle < 1.0
    assert abs(s_est / s - 1) < 0.03
    assert np.linalg.norm(T[:3, 3] - t) < 0.003
    assert out["fitness"] > 0.9 and out["rmse_m"] < out["parameters"]["noise_bound_m"]
    assert out["inliers"] >= 3 and out["correspondences"] >= out["inliers"]
    w, x, y, z = out["rotation_quat_wxyz"]
    assert abs(w * w + x * x + y * y + z * z - 1) < 1e-9
    if not scale:
        assert out["scale"] == 1.0


def test_correspondence_mode_recovers_a_similarity_under_90_percent_outliers(phantom):
    V, _, _ = phantom
    rng = np.random.default_rng(4)
    src = V[rng.choice(len(V), 1000, replace=False)]
    s, R, t = 1.7, rot_z(2.0), np.array([0.3, -0.1, 0.2])
    dst = (s * (R @ src.T)).T + t + rng.normal(scale=0.0005, size=src.shape)
    bad = rng.random(1000) < 0.9
    dst[bad] = rng.uniform(-0.3, 0.3, (bad.sum(), 3)) + t
    out = frdac.registration.register(src, dst, correspondences=True, noise_bound=0.003)
    assert out["ok"], out["reason"]
    assert out["parameters"]["mode"] == "correspondences"
    T = np.asarray(out["T_target_source"])
    assert abs(out["scale"] / s - 1) < 0.01
    assert np.degrees(np.arccos(np.clip((np.trace(T[:3, :3] / out["scale"] @ R.T) - 1) / 2, -1, 1))) < 1.0
    assert np.linalg.norm(T[:3, 3] - t) < 0.005
    assert out["max_clique"] >= out["inliers"] * 0.9 and abs(out["inliers"] - (~bad).sum()) <= 0.05 * (~bad).sum()
    mismatch = frdac.registration.register(src, dst[:-1], correspondences=True, noise_bound=0.003)
    assert not mismatch["ok"] and "as many target points" in mismatch["reason"]


def test_register_failures_are_statuses_and_bad_arrays_raise(phantom):
    V, _, _ = phantom
    out = frdac.registration.register(V[:20], V[:20])
    assert not out["ok"] and out["status"] == "invalid_input" and "too few points" in out["reason"]
    with pytest.raises(ValueError, match="not finite"):
        frdac.registration.register(np.where(np.arange(len(V))[:, None] == 3, np.nan, V), V)
    with pytest.raises(ValueError, match="empty"):
        frdac.registration.register(np.zeros((0, 3)), V)
    with pytest.raises(ValueError, match="voxel"):
        frdac.registration.register(V, V, voxel=-1.0)
    with pytest.raises(ValueError, match="scale prior"):
        frdac.registration.register(V, V, scale_min=2.0, scale_max=1.0)


def test_tracker_follows_a_moving_cloud(phantom):
    V, _, _ = phantom
    tracker = frdac.registration.Tracker(V)
    statuses = []
    for k in range(4):
        t = np.array([0.0, 0.0, 0.25]) + 0.0005 * k
        r = tracker.update(V + t)
        statuses.append(r["status"])
        assert r["T_camera_model"].shape == (4, 4)
        assert np.linalg.norm(r["T_camera_model"][:3, 3] - t) < 0.003
    assert statuses[0] == "initialized" and all(s in ("tracked", "re_extracted") for s in statuses[1:])
    bad = tracker.update(np.zeros((10, 3)))
    assert bad["status"] == "failed" and bad["holding_last_good"]


def test_the_controller_is_passive_on_random_input():
    rng = np.random.default_rng(3)
    c = frdac.control.DissipativeController()
    tip = np.zeros(3)
    delivered = 0.0
    for _ in range(3000):
        tip = tip + rng.normal(scale=0.0005, size=3)
        o = c.step(rng.normal(size=3), rng.normal(size=3), tip, rng.uniform(-0.005, 0.02))
        assert np.isfinite(o.force).all() and o.regime in ("off", "elastic", "slip", "released")
        delivered += o.delivered_energy
    led = c.ledger
    assert led.max_prefix <= 1e-12
    assert abs(led.delivered - delivered) <= 1e-12 * max(1.0, abs(delivered))
    assert led.dissipated >= 0.0 and led.max_identity_residual < 1e-12
    c.reset()
    assert c.ledger.delivered == 0.0


def test_the_controller_engages_inside_the_region_and_releases_outside():
    c = frdac.control.DissipativeController(d_safe=0.010)
    assert c.step([0, 0, 1], [0, 0, -1], [0, 0, 0], 0.02).regime == "off"
    c.step([0, 0, 1], [0, 0, -1], [0, 0, 0], 0.008)
    o = c.step([0, 0, 1], [0, 0, -1], [0, 0, -0.001], 0.007)  # pushing in along -v_pen
    assert o.regime in ("elastic", "slip") and o.force[2] > 0  # resists: pushes back along v_pen
    assert c.step([0, 0, 1], [0, 0, -1], [0, 0, -0.001], float("inf")).regime == "off"
    with pytest.raises(ValueError, match="NaN"):
        c.step([0, 0, 1], [0, 0, -1], [0, 0, 0], float("nan"))
    with pytest.raises(ValueError, match="not finite"):
        c.step([0, np.nan, 1], [0, 0, -1], [0, 0, 0], 0.005)
    with pytest.raises(ValueError):
        frdac.control.DissipativeController(sigma0=-1.0)


def test_the_virtual_surgeon_steps_free_and_constrained():
    vs = frdac.control.VirtualSurgeon(epsilon=0.008, stride_max=0.002)
    targets = np.array([[0, 0, 0.05], [0, 0.05, 0.05]])
    u = vs.update_target(targets, [0, 0, 0])
    assert u["valid"] and u["index"] == 0 and np.allclose(u["v_mov"], [0, 0, 1])
    free = vs.step([0, 0, 0], u["target"], False, [0, 0, 0])
    assert free["kind"] == "free" and np.allclose(free["dx"], [0, 0, 0.002])
    con = vs.step([0, 0, 0], u["target"], True, [1.0, 0, 0])
    assert con["kind"] == "constrained" and np.allclose(con["dx"], [0.002, 0, 0])
    assert vs.update_target(targets, [0, 0, 0.049])["index"] == 1
    with pytest.raises(ValueError):
        frdac.control.VirtualSurgeon(constrained_step="sideways")


def test_the_virtual_surgeon_reaches_a_target_behind_the_constraint_when_asked():
    targets = np.array([[0, 0, 0], [0.05, 0, 0]])
    tip, up = [0.005, 0, 0.012], [0, 0, 1.0]  # 12 mm above the target, 5 mm across
    literal = frdac.control.VirtualSurgeon(epsilon=0.008)
    assert not literal.update_target(targets, tip, blocked=up)["advanced"]
    vs = frdac.control.VirtualSurgeon(epsilon=0.008, reach_when_blocked=True)
    assert not vs.update_target(targets, tip)["advanced"]  # not blocked: Algorithm 1's radius
    u = vs.update_target(targets, tip, blocked=up)
    assert u["advanced"] and u["reached_blocked"] and u["index"] == 1
    with pytest.raises(ValueError):
        vs.update_target(targets, tip, blocked=[0, np.nan, 1])

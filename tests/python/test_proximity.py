"""frdac.proximity: the Python query equals the C++ query exactly, query_many equals query, the
GIL is released in query_many, and bad input raises ValueError without touching the model."""
import os
import threading
import time

import numpy as np
import pytest

import frdac
from conftest import random_capsules, run

FIELDS = ("d_min", "d_axis", "tool", "tissue", "triangle")


def python_answers(model, p0, p1, r):
    rows = []
    for a, b, rad in zip(p0, p1, r):
        q = model.query(a, b, rad)
        assert q.status == "ok"
        rows.append([q.d_min, q.d_axis, *q.point_tool, *q.point_tissue, float(q.triangle)])
    return np.array(rows)


def cpp_answers(tmp_path, V, F, p0, p1, r, deformed=None):
    ref = os.environ.get("FRDAC_QUERY_REFERENCE")
    if not ref:
        pytest.skip("FRDAC_QUERY_REFERENCE is not set")
    mesh = tmp_path / "mesh.ply"
    frdac.io.write_mesh(str(mesh), V, F)  # binary PLY: doubles round-trip exactly
    caps = tmp_path / "capsules.bin"
    np.column_stack([p0, p1, r]).astype("<f8").tofile(caps)
    out = tmp_path / "answers.bin"
    argv = [ref, str(mesh), str(caps), str(out)]
    if deformed is not None:
        frdac.io.write_mesh(str(tmp_path / "deformed.ply"), deformed, F)
        argv.append(str(tmp_path / "deformed.ply"))
    run(argv)
    return np.fromfile(out, dtype="<f8").reshape(-1, 9)


def test_query_on_1000_random_capsules_equals_the_cpp_query_exactly(tmp_path, phantom):
    V, F, _ = phantom
    p0, p1, r = random_capsules(V, 1000, seed=11)
    model = frdac.proximity.Model(V, F)
    py = python_answers(model, p0, p1, r)
    cpp = cpp_answers(tmp_path, V, F, p0, p1, r)
    assert py.shape == cpp.shape == (1000, 9)
    assert np.array_equal(py, cpp)  # bit for bit, every field
    assert (py[:, 0] < 0.030).all() and (py[:, 0] > -0.010).all()  # the capsules are near the tissue


def test_after_a_deformation_update_the_query_still_equals_the_cpp_query(tmp_path, phantom):
    V, F, L = phantom
    deform = frdac.phantom.Deformation(V, F, L, level="fast", seed=5)
    V2 = deform.vertices_at(0.33)
    assert np.abs(V2 - V).max() > 1e-3  # really deformed
    p0, p1, r = random_capsules(V, 300, seed=12)
    model = frdac.proximity.Model(V, F)
    info = model.update(V2)
    assert info["version"] == model.version
    assert np.array_equal(python_answers(model, p0, p1, r), cpp_answers(tmp_path, V, F, p0, p1, r, deformed=V2))


def test_query_many_equals_query_and_brute_force(phantom):
    V, F, _ = phantom
    p0, p1, r = random_capsules(V, 500, seed=13)
    model = frdac.proximity.Model(V, F)
    d = model.query_many(p0, p1, r)
    assert d.shape == (500,) and d.dtype == np.float64
    one = np.array([model.query(a, b, rad).d_min for a, b, rad in zip(p0, p1, r)])
    assert np.array_equal(d, one)
    d2, tool, tissue = model.query_many(p0, p1, r, return_points=True)
    assert np.array_equal(d, d2) and tool.shape == tissue.shape == (500, 3)
    for k in range(0, 500, 25):
        bf = frdac.proximity.brute_force(V, F, p0[k], p1[k], r[k])
        assert abs(bf.d_min - d[k]) <= 1e-12
    # a scalar radius and a cut-off
    far = model.query_many(p0 + 1.0, p1 + 1.0, 0.001, max_clearance=0.05)
    assert np.isinf(far).all()


def test_update_pose_answers_as_the_transformed_mesh(phantom):
    V, F, _ = phantom
    a = 0.4
    R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
    s, t = 1.05, np.array([0.01, -0.02, 0.03])
    posed = frdac.proximity.Model(V, F)
    posed.update_pose(s, R, t)
    moved = frdac.proximity.Model((s * (R @ V.T)).T + t, F)
    p0, p1, r = random_capsules((s * (R @ V.T)).T + t, 200, seed=14)
    assert np.allclose(posed.query_many(p0, p1, r), moved.query_many(p0, p1, r), rtol=0, atol=1e-12)


def test_query_many_releases_the_gil(phantom):
    """While one thread is inside query_many, another Python thread keeps running. With the GIL
    held for the whole call, no main-thread tick could fall inside the call's middle half."""
    V, F, _ = phantom
    p0, p1, r = random_capsules(V, 20000, seed=15)
    model = frdac.proximity.Model(V, F)
    model.query_many(p0[:100], p1[:100], r[:100])  # warm
    span = {}

    def worker():
        span["t0"] = time.perf_counter()
        model.query_many(np.tile(p0, (10, 1)), np.tile(p1, (10, 1)), np.tile(r, 10))
        span["t1"] = time.perf_counter()

    th = threading.Thread(target=worker)
    ticks = []
    th.start()
    while th.is_alive():
        ticks.append(time.perf_counter())
    th.join()
    t0, t1 = span["t0"], span["t1"]
    assert t1 - t0 > 0.05, "the batch is too small to observe"
    lo, hi = t0 + 0.25 * (t1 - t0), t0 + 0.75 * (t1 - t0)
    inside = sum(lo <= x <= hi for x in ticks)
    assert inside > 10, f"only {inside} main-thread ticks during the middle of query_many: the GIL is held"


def test_two_threads_query_one_model_and_get_the_serial_answers(phantom):
    V, F, _ = phantom
    p0, p1, r = random_capsules(V, 2000, seed=16)
    model = frdac.proximity.Model(V, F)
    serial = model.query_many(p0, p1, r)
    out = [None, None]

    def worker(i):
        out[i] = model.query_many(p0, p1, r)

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert np.array_equal(out[0], serial) and np.array_equal(out[1], serial)


@pytest.mark.parametrize("bad, message", [
    (lambda V, F: frdac.proximity.Model(np.where(np.arange(len(V))[:, None] == 7, np.nan, V), F), "row 7 is not finite"),
    (lambda V, F: frdac.proximity.Model(V[:, :2], F), "expected shape (N, 3)"),
    (lambda V, F: frdac.proximity.Model(V, F.astype(float)), "integer array"),
    (lambda V, F: frdac.proximity.Model(V, np.where(F == 0, len(V), F)), "outside [0,"),
    (lambda V, F: frdac.proximity.Model(V, np.where(F == 0, -1, F)), "outside [0,"),
    (lambda V, F: frdac.proximity.Model(V, F, mode="fast"), "certified|implicit|refit"),
    (lambda V, F: frdac.proximity.Model(V + 1000.0, F), "100"),
])
def test_bad_model_input_raises_value_error(phantom, bad, message):
    V, F, _ = phantom
    with pytest.raises(ValueError) as e:
        bad(V, F)
    assert message in str(e.value)


def test_bad_query_and_update_input_raise_and_keep_the_model(phantom):
    V, F, _ = phantom
    model = frdac.proximity.Model(V, F)
    p = V[0] + 0.01
    before = model.query(p, p, 0.001).d_min
    version = model.version
    with pytest.raises(ValueError, match="not finite"):
        model.query([np.nan, 0, 0], p, 0.001)
    with pytest.raises(ValueError, match=">= 0"):
        model.query(p, p, -0.001)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        model.query([0, 0], p, 0.001)
    with pytest.raises(ValueError, match="expected 12000 vertices"):
        model.update(V[:-1])
    with pytest.raises(ValueError, match="not finite"):
        model.update(np.full_like(V, np.inf))
    with pytest.raises(ValueError, match="InvalidPose|pose|rotation"):
        model.update_pose(1.0, 2.0 * np.eye(3), [0, 0, 0])
    with pytest.raises(ValueError):
        model.update_pose(0.0, np.eye(3), [0, 0, 0])
    with pytest.raises(ValueError, match="same number of rows"):
        model.query_many(np.zeros((3, 3)), np.zeros((2, 3)), 0.001)
    with pytest.raises(ValueError, match="radius"):
        model.query_many(np.zeros((3, 3)), np.zeros((3, 3)), np.array([0.001, np.nan, 0.0]))
    assert model.version == version
    assert model.query(p, p, 0.001).d_min == before

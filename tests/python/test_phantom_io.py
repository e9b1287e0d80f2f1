"""frdac.phantom and frdac.io: the same meshes as the CLI, exact file round trips, zero-copy
outputs, and OSError / ValueError with the C++ message for bad files and arguments."""
import os

import numpy as np
import pytest

import frdac
from conftest import run


def test_generate_equals_the_cli_phantom_exactly(tmp_path, cli, phantom):
    V, F, L = phantom
    assert V.shape == (12000, 3) and V.dtype == np.float64
    assert F.shape == (23996, 3) and F.dtype == np.int32
    assert L.shape == (12000,) and L.dtype == np.uint8
    out = tmp_path / "p.ply"
    run([cli, "phantom", "--triangles", "23996", "--seed", "5", "--out", str(out)])
    V2, F2 = frdac.io.read_mesh(str(out))
    assert np.array_equal(V, V2) and np.array_equal(F, F2)


def test_deformation_equals_the_cli_deformed_phantom(tmp_path, cli, phantom):
    V, F, L = phantom
    out = tmp_path / "d.ply"
    run([cli, "phantom", "--triangles", "23996", "--seed", "5", "--level", "fast", "--time", "0.3",
         "--out", str(out), "--no-check"])
    Vd, _ = frdac.io.read_mesh(str(out))
    d = frdac.phantom.Deformation(V, F, L, level="fast", seed=5)
    assert np.array_equal(d.vertices_at(0.3), Vd)
    assert d.level_at(0.3) == "fast"
    assert 0.0 <= d.scale_at(0.3) <= 1.0
    assert d.weights.shape == (12000,)
    assert np.array_equal(frdac.phantom.Deformation(V, F, L, level="static", seed=5).vertices_at(1.0), V)


def test_outputs_are_not_copies(phantom):
    V, F, _ = phantom
    for a in (V, F):
        assert not a.flags["OWNDATA"]  # the array views the C++ vector it was moved from
        assert a.flags["C_CONTIGUOUS"]


@pytest.mark.parametrize("ext", ["ply", "stl", "obj"])
def test_mesh_files_round_trip(tmp_path, phantom, ext):
    V, F, _ = phantom
    path = tmp_path / f"m.{ext}"
    frdac.io.write_mesh(str(path), V, F)
    V2, F2 = frdac.io.read_mesh(str(path))
    assert np.array_equal(F, F2)
    if ext == "stl":  # binary STL stores float32
        assert np.allclose(V, V2, atol=1e-7, rtol=0)
    else:
        assert np.array_equal(V, V2)


@pytest.mark.parametrize("ext", ["ply", "pcd"])
def test_cloud_files_round_trip_with_units(tmp_path, phantom, ext):
    V, _, _ = phantom
    n = np.tile([0.0, 0.0, 1.0], (len(V), 1))
    path = tmp_path / f"c.{ext}"
    frdac.io.write_cloud(str(path), V, normals=n, binary=False, units="mm")
    P, N = frdac.io.read_cloud(str(path), units="mm")
    assert np.allclose(P, V, atol=1e-15, rtol=1e-15) and np.array_equal(N, n)
    Pm, _ = frdac.io.read_cloud(str(path))  # read as metres: 1000x
    assert np.allclose(Pm, 1000.0 * V)
    frdac.io.write_cloud(str(path), V)
    P, N = frdac.io.read_cloud(str(path))
    assert np.array_equal(P, V) and N is None
    assert frdac.io.metres_per("mm") == 1e-3


def test_bad_files_raise_os_error_with_the_cpp_message(tmp_path):
    with pytest.raises(OSError, match="no such file"):
        frdac.io.read_mesh(str(tmp_path / "missing.ply"))
    bad = tmp_path / "bad.ply"
    bad.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n")
    with pytest.raises(OSError, match="bad.ply"):
        frdac.io.read_mesh(str(bad))
    (tmp_path / "dir.pcd").mkdir()
    with pytest.raises(OSError, match="directory"):
        frdac.io.read_cloud(str(tmp_path / "dir.pcd"))
    with pytest.raises(OSError):
        frdac.io.write_mesh(str(tmp_path / "nodir" / "x.ply"), np.zeros((3, 3)), np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match="unit"):
        frdac.io.read_mesh(str(bad), units="furlong")


def test_a_failed_write_keeps_the_old_file(tmp_path, phantom):
    V, F, _ = phantom
    path = tmp_path / "keep.ply"
    frdac.io.write_mesh(str(path), V, F)
    good = path.read_bytes()
    with pytest.raises(ValueError):
        frdac.io.write_mesh(str(path), V, F + len(V))  # rejected before anything is written
    assert path.read_bytes() == good
    assert sorted(os.listdir(tmp_path)) == ["keep.ply"]  # no temporary left behind


def test_bad_phantom_requests_raise_value_error(phantom):
    V, F, L = phantom
    with pytest.raises(ValueError, match="even|odd"):
        frdac.phantom.generate(triangles=23995)
    with pytest.raises(ValueError, match="level"):
        frdac.phantom.Deformation(V, F, L, level="hurricane")
    with pytest.raises(ValueError, match="labels"):
        frdac.phantom.Deformation(V, F, L[:-1], level="fast")
    with pytest.raises(ValueError, match="finite"):
        frdac.phantom.Deformation(V, F, L, level="fast").vertices_at(np.nan)
    with pytest.raises(TypeError):
        frdac.phantom.generate(triangles=-2)  # not an unsigned count

"""Shared fixtures of the Python API tests (run by ctest; see tests/python/CMakeLists.txt)."""
import os
import subprocess

import numpy as np
import pytest

import frdac


@pytest.fixture(scope="session")
def phantom():
    """The 23,996-triangle phantom of seed 5 with labels (V, F, L)."""
    return frdac.phantom.generate(triangles=23996, seed=5, labels=True)


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("FRDAC_CLI")
    if not path or not os.path.exists(path):
        pytest.skip("FRDAC_CLI (the frdac executable) is not set")
    return path


def run(argv, **kw):
    """Runs a child process from argv (never a shell); fails the test with its stderr on error."""
    p = subprocess.run(argv, capture_output=True, text=True, **kw)
    assert p.returncode == 0, f"{argv[0]} exited {p.returncode}: {p.stderr[-2000:]}"
    return p


def random_capsules(V, n, seed):
    """n capsules near the surface: a vertex, pushed out 0-30 mm, a random axis up to 20 mm,
    radius 0-5 mm."""
    rng = np.random.default_rng(seed)
    c = V.mean(axis=0)
    base = V[rng.integers(0, len(V), n)]
    out = base - c
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    p0 = base + out * rng.uniform(-0.005, 0.030, (n, 1))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    p1 = p0 + d * rng.uniform(0.0, 0.020, (n, 1))
    r = rng.uniform(0.0, 0.005, n)
    return p0, p1, r

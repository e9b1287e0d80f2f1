#!/usr/bin/env python3
"""The cost of the Python API over the C++ query (docs/BENCHMARKS.md, "Python API").

Same phantom, same capsules, same process: the plain C++ loop (`Model._cpp_loop_seconds`, no Python
inside), `Model.query` called once per capsule from a Python loop, and `Model.query_many` on the
whole batch, in interleaved passes over the same capsules (medians over `--repeats` passes; the
machines are shared, interleaving makes a load change hit all three alike). Prints one JSON object.

Usage: PYTHONPATH=build/release/python /usr/bin/python3 bench/python/overhead.py [--triangles N]
       [--capsules K] [--repeats R] [--seed S]
"""
import argparse
import json
import os
import platform
import statistics
import sys
import time

import numpy as np

import frdac


def machine():
    model = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def capsules(V, n, seed):
    """Tool-like capsules near the surface: a vertex pushed 0-30 mm out, a 0-20 mm axis, 0-5 mm radius."""
    rng = np.random.default_rng(seed)
    base = V[rng.integers(0, len(V), n)]
    out = base - V.mean(axis=0)
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    p0 = base + out * rng.uniform(0.0, 0.030, (n, 1))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return p0, p0 + d * rng.uniform(0.0, 0.020, (n, 1)), rng.uniform(0.0, 0.005, n)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=122806)
    ap.add_argument("--capsules", type=int, default=10000)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    if a.capsules < 1 or a.repeats < 1:
        ap.error("--capsules and --repeats must be >= 1")
    V, F = frdac.phantom.generate(triangles=a.triangles)
    m = frdac.proximity.Model(V, F)
    P0, P1, R = capsules(V, a.capsules, a.seed)
    rows = list(zip(P0, P1, R.tolist()))  # the numpy rows a user's loop would pass
    m.query_many(P0, P1, R)  # complete the lazy entries once, as the 1 kHz loop has them

    query = m.query

    def python_loop():
        for p0, p1, r in rows:
            query(p0, p1, r)

    def timed(fn):
        t0 = time.perf_counter()
        fn()
        return (time.perf_counter() - t0) / a.capsules

    # Interleaved passes (C++, Python loop, batch) so a load change hits all three alike; the
    # figures are medians over the passes, the overhead the median of the per-pass differences.
    cpp, one, many = [], [], []
    for _ in range(a.repeats):
        cpp.append(m._cpp_loop_seconds(P0, P1, R, 1))
        one.append(timed(python_loop))
        many.append(timed(lambda: m.query_many(P0, P1, R)))
    med = statistics.median
    print(json.dumps({
        "machine": machine(),
        "python": sys.version.split()[0],
        "triangles": a.triangles,
        "capsules": a.capsules,
        "repeats": a.repeats,
        "cpp_loop_us": med(cpp) * 1e6,
        "query_us": med(one) * 1e6,
        "query_overhead_us": med([o - c for o, c in zip(one, cpp)]) * 1e6,
        "query_many_us": med(many) * 1e6,
        "query_many_ratio": med([b / c for b, c in zip(many, cpp)]),
    }, indent=2))


if __name__ == "__main__":
    main()

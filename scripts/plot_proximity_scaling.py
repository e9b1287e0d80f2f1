#!/usr/bin/python3
"""Draws the proximity scaling curve from `frdac bench proximity --scaling`'s JSON, for every
method in all rows (DIBS, CGAL, Embree): the query median against the triangle count (log x, with
its fitted a + b ln n line), the query p99, the per-frame update (log-log, with its fitted power
law) and the memory per triangle.

Usage: /usr/bin/python3 scripts/plot_proximity_scaling.py scaling.json proximity_scaling.png
Debian's python3-matplotlib only (Agg backend, no display needed).
"""
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from plot_common import read_json_argument, save_png_atomic  # noqa: E402

LABELS = {"dibs_certified": "DIBS (ours, certified)", "cgal_aabb": "CGAL AABB tree (rebuild)",
          "embree": "Embree 3 (refit)"}
COLOURS = {"dibs_certified": "#2ca02c", "cgal_aabb": "#1f77b4", "embree": "#ff7f0e"}


def main(argv):
    doc = read_json_argument(argv, __doc__)
    if doc is None:
        return 2
    scaling = doc.get("scaling", {})
    rows = scaling.get("rows", [])
    fits = scaling.get("fits", {})
    if len(rows) < 2:
        print("fewer than 2 scaling rows in " + argv[1], file=sys.stderr)
        return 1
    names = [m for m in LABELS if all(m in r["methods"] for r in rows)]
    if not names:
        print("no method is in every row of " + argv[1], file=sys.stderr)
        return 1
    n = [r["triangles"] for r in rows]
    fig, (aq, ap, au, am) = plt.subplots(1, 4, figsize=(15.0, 3.8), dpi=150)
    xs = [n[0] * (n[-1] / n[0]) ** (k / 50.0) for k in range(51)]
    for m in names:
        c = COLOURS[m]
        med = [r["methods"][m]["query_median_us"] for r in rows]
        p99 = [r["methods"][m]["query_p99_us"] for r in rows]
        upd = [r["methods"][m]["update_ms"] for r in rows]
        bpt = [r["methods"][m]["bytes_per_triangle"] for r in rows]
        fit = fits.get(m, {})
        q = fit.get("query_median_us_vs_ln_n")
        lab = LABELS[m] + (f" ({q['per_doubling_us']:+.2f} us per doubling)" if q else "")
        aq.plot(n, med, "o-", color=c, label=lab)
        if q:
            aq.plot(xs, [q["intercept"] + q["slope"] * math.log(x) for x in xs], ":", color=c, linewidth=1)
        ap.plot(n, p99, "s-", color=c, label=LABELS[m])
        u = fit.get("update_power")
        lin = fit.get("update_ms_vs_n")
        lab = LABELS[m] + (f" (n^{u['exponent']:.2f}; {lin['slope_ns_per_triangle']:.1f} ns/triangle)" if u and lin
                           else "")
        au.plot(n, upd, "o-", color=c, label=lab)
        if u:
            au.plot(xs, [u["coefficient_ms"] * x ** u["exponent"] for x in xs], ":", color=c, linewidth=1)
        am.plot(n, bpt, "o-", color=c, label=LABELS[m])
    aq.set_xscale("log")
    aq.set_xlabel("triangles")
    aq.set_ylabel("query median [us]")
    aq.set_title("capsule query median (dotted: a + b ln n)", fontsize=8)
    ap.set_xscale("log")
    ap.set_yscale("log")
    ap.set_xlabel("triangles")
    ap.set_ylabel("query p99 [us]")
    ap.set_title("capsule query p99", fontsize=8)
    au.set_xscale("log")
    au.set_yscale("log")
    au.set_xlabel("triangles")
    au.set_ylabel("update per camera frame [ms]")
    au.set_title("per-frame update (dotted: c n^k)", fontsize=8)
    am.set_xscale("log")
    am.set_xlabel("triangles")
    am.set_ylabel("heap bytes per triangle")
    am.set_ylim(bottom=0)
    am.set_title("memory after build + first frame", fontsize=8)
    for a in (aq, ap, au, am):
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=6, loc="lower right" if a is am else "upper left")
    fig.suptitle(doc.get("machine", ""), fontsize=7)
    fig.tight_layout()
    save_png_atomic(fig, argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

#!/usr/bin/python3
"""Draws the paper-like Fig. 2 (FPFH_old vs FPFH_new mean vertex error over registration sizes)
from `frdac study registration`'s registration_study.json.

Usage: /usr/bin/python3 scripts/plot_registration_study.py registration_study.json fig2_fpfh_reuse.png
Debian's python3-matplotlib only (Agg backend, no display needed).
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from plot_common import read_json_argument, save_png_atomic  # noqa: E402


def main(argv):
    study = read_json_argument(argv, __doc__)
    if study is None:
        return 2
    rows = study.get("fpfh_reuse", [])
    if not rows:
        print("no fpfh_reuse rows in " + argv[1], file=sys.stderr)
        return 1
    sizes = [r["size"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.4, 3.8), dpi=150)
    width = 0.35
    xs = list(range(len(sizes)))
    for off, key, label, colour in ((-width / 2, "fpfh_old", "FPFH_old (reused)", "#1f77b4"),
                                    (width / 2, "fpfh_new", "FPFH_new (re-extracted)", "#ff7f0e")):
        means = [r[key + "_error_mm"]["mean"] for r in rows]
        sds = [r[key + "_error_mm"]["sd"] for r in rows]
        ax.bar([x + off for x in xs], means, width, yerr=sds, capsize=3, label=label, color=colour)
        for x, r in zip(xs, rows):
            pts = r.get(key + "_errors_mm", [])
            ax.plot([x + off] * len(pts), pts, "k.", markersize=2)
    top = max(max(r["fpfh_old_error_mm"]["max"], r["fpfh_new_error_mm"]["max"]) for r in rows)
    for x, r in zip(xs, rows):
        p = r.get("welch_p")
        txt = "n.s." if (p is None or p >= 0.05) else ("*" if p >= 0.01 else ("**" if p >= 0.001 else "***"))
        ax.text(x, top * 1.05, txt, ha="center", va="bottom", fontsize=8)
    ax.set_xticks(xs)
    ax.set_xticklabels([f"({s:,}, {s:,})" for s in sizes], rotation=30, ha="right", fontsize=7)
    ax.set_xlabel("registration size")
    ax.set_ylabel("mean vertex error [mm]")
    ax.set_ylim(0, top * 1.2)
    n = rows[0]["fpfh_old_error_mm"]["n"]
    ax.set_title(f"Expiration registered with reused vs new FPFH correspondences ({n} seeds, Welch t-test)",
                 fontsize=8)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.45), ncol=2)
    fig.tight_layout()
    save_png_atomic(fig, argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

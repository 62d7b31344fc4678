#!/usr/bin/python3
"""Learning curves from hyperrl's progress.csv (one or more runs) as a PNG.

    /usr/bin/python3 tools/plot_progress.py runs/quick [runs/mlp ...] --out docs/quick_learning.png

Each argument is a run directory (its progress.csv) or a CSV file. Panels: rollout/ep_rew_mean,
rollout/mpe_mean and eval/maxpe_mean (path-error runs) against time/total_timesteps, plus
train/approx_kl, train/clip_fraction, train/explained_variance and train/std. Panels whose column is
empty in every run are left out. Needs Debian's python3-matplotlib (/usr/bin/python3).
"""
import argparse
import csv
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PANELS = [
    ("rollout/ep_rew_mean", "mean episode return (last 100)"),
    ("rollout/mpe_mean", "mean path error MPE, m (last 100)"),
    ("rollout/maxpe_mean", "mean MaxPE, m (last 100)"),
    ("eval/maxpe_mean", "eval: mean MaxPE, m (fixed set)"),
    ("eval/return_mean", "eval: mean return (fixed set)"),
    ("rollout/termination_rate", "termination rate"),
    ("train/approx_kl", "approx KL"),
    ("train/clip_fraction", "clip fraction"),
    ("train/explained_variance", "explained variance"),
    ("train/std", "policy std"),
]


def read_csv(path):
    if os.path.isdir(path):
        path = os.path.join(path, "progress.csv")
    with open(path) as f:
        rows = list(csv.DictReader(f))
    cols = {}
    for r in rows:
        for k, v in r.items():
            cols.setdefault(k, []).append(float(v) if v not in ("", None) else math.nan)
    return cols


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="+", help="run directories or progress.csv files")
    ap.add_argument("--out", required=True, help="PNG to write")
    ap.add_argument("--x", default="time/total_timesteps",
                    help="x column (time/total_timesteps or time/time_elapsed)")
    ap.add_argument("--title", default="")
    args = ap.parse_args()

    runs = [(os.path.basename(os.path.normpath(r)), read_csv(r)) for r in args.runs]
    panels = [(k, t) for k, t in PANELS
              if any(k in c and any(not math.isnan(v) and v != 0 for v in c[k]) for _, c in runs)
              or k == "rollout/termination_rate"]
    if not panels:
        raise SystemExit("no plottable columns in " + ", ".join(args.runs))
    ncol = 2
    nrow = (len(panels) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(11, 3.0 * nrow), squeeze=False)
    for ax, (key, title) in zip(axes.flat, panels):
        for name, c in runs:
            if key not in c:
                continue
            pts = [(x, y) for x, y in zip(c[args.x], c[key]) if not math.isnan(y)]
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], label=name,
                        marker="o" if key.startswith("eval/") else None, ms=3)
        if key.endswith("maxpe_mean") and key.startswith("eval/"):
            ax.set_yscale("log")  # from hundreds of metres (diverged) down to a few
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(args.x)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=8)
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print("wrote", args.out)


if __name__ == "__main__":
    main()

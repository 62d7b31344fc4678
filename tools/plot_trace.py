#!/usr/bin/python3
"""Paper Figs. 3–5 and the flown path: plots episode traces written by `hyperrl eval` (traces/*.csv),
`hyperrl fly --trace` or `hyperrl simulate --trace`.

Usage: tools/plot_trace.py OUT_PREFIX TRACE.csv [TRACE2.csv ...]
Writes OUT_PREFIX_lambda.png (the failure signal, Fig. 3), OUT_PREFIX_states.png (attitude, altitude,
path error and controls against time, Figs. 4–5; one line per trace) and OUT_PREFIX_path3d.png
(the path flown against the reference).
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: empty trace")
    cols = {k: [float(r[k]) for r in rows] for k in rows[0] if k}
    return os.path.splitext(os.path.basename(path))[0], cols


def get(c, *names):
    for n in names:
        if n in c:
            return c[n]
    return None


def main(prefix, paths):
    traces = [load(p) for p in paths]
    # Fig. 3: λ_val of each actuator against time
    fig, ax = plt.subplots(figsize=(8, 3))
    for name, c in traces:
        for key, lab in (("lam_val_Ar", "right aileron"), ("lam_val_Al", "left aileron"), ("lam_val_R", "rudder")):
            v = get(c, key)
            if v and any(abs(x) > 0 for x in v):
                ax.step(c["t_s"], v, where="post", label=f"{name}: {lab}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("λ_val (fraction of δ_sat)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(prefix + "_lambda.png", dpi=120)

    # Figs. 4–5: states and controls
    panels = [("phi", "bank φ (deg)", 180 / math.pi), ("theta", "pitch θ (deg)", 180 / math.pi),
              ("pd", "altitude −p_d (m)", -1.0), ("path_error", "path error (m)", 1.0),
              ("dAl", "δA_l (deg)", 180 / math.pi), ("dAr", "δA_r (deg)", 180 / math.pi),
              ("dR", "δR (deg)", 180 / math.pi), ("dE", "δE (deg)", 180 / math.pi), ("n", "n (rev/s)", 1.0)]
    fig, axes = plt.subplots(3, 3, figsize=(13, 8), sharex=True)
    for ax, (key, label, scale) in zip(axes.flat, panels):
        for name, c in traces:
            if key in c:
                ax.plot(c["t_s"], [scale * x for x in c[key]], lw=1, label=name)
        if key == "pd" and traces and "pd_ref" in traces[0][1]:
            ax.plot(traces[0][1]["t_s"], [-x for x in traces[0][1]["pd_ref"]], "k--", lw=0.8, label="reference")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(prefix + "_states.png", dpi=120)

    # The path flown in 3-D against the reference
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    for name, c in traces:
        ax.plot(c["pe"], c["pn"], [-x for x in c["pd"]], lw=1, label=name)
    c0 = traces[0][1]
    if "pn_ref" in c0:
        ax.plot(c0["pe_ref"], c0["pn_ref"], [-x for x in c0["pd_ref"]], "k--", lw=0.8, label="reference")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_zlabel("altitude (m)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(prefix + "_path3d.png", dpi=120)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])

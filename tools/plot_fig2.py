#!/usr/bin/python3
"""Paper Fig. 2: average MaxPE against stuck deflection per actuator, static and flutter.

Usage: tools/plot_fig2.py EVAL_DIR/maxpe_by_deflection.csv OUT.png
Reads the CSV written by `hyperrl eval` (one curve per run) or by `hyperrl report` (one per
variant, pooled over seeds); columns policy,protocol,actuator,lam_bar,episodes,maxpe_mean.
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ACTUATORS = ["right_aileron", "left_aileron", "rudder"]
PROTOCOLS = ["static", "flutter"]


def main(src, out):
    data = defaultdict(list)  # (protocol, actuator, policy) -> [(lam, maxpe)]
    with open(src) as f:
        for row in csv.DictReader(f):
            data[(row["protocol"], row["actuator"], row["policy"])].append(
                (float(row["lam_bar"]), float(row["maxpe_mean"])))
    policies = sorted({k[2] for k in data})
    fig, axes = plt.subplots(len(PROTOCOLS), len(ACTUATORS), figsize=(12, 6), sharex=True,
                             squeeze=False)
    for i, proto in enumerate(PROTOCOLS):
        for j, act in enumerate(ACTUATORS):
            ax = axes[i][j]
            for pol in policies:
                pts = sorted(data.get((proto, act, pol), []))
                if pts:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=pol)
            ax.axhline(25.0, color="grey", lw=0.8, ls="--")
            ax.set_title(f"{proto}: {act.replace('_', ' ')}")
            ax.set_xlabel("stuck deflection λ̄ (fraction of saturation)")
            ax.set_ylabel("average MaxPE (m)")
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])

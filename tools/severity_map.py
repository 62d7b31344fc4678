#!/usr/bin/python3
"""The failure-severity map: per level, architecture and episode set, mean and 99th-percentile
MaxPE and lost episodes per 1000, with 95 % intervals, and each architecture against the MLP.

    tools/severity_map.py --level 0=study/eval/episodes.csv --level 3=map/level3/eval/episodes.csv
        [--variants mlp,film_hc,lora64] [--seeds 1,2,3,4,5] [--resamples 2000]
        [--actuator rudder] [--csv OUT.csv] [--figure OUT.png]

Each --level names `hyperrl eval`'s episodes.csv (or a .csv.gz of its first columns) of runs trained and flown at that level
(configs/env/severity/levelK.yaml); runs are named VARIANT_sSEED. A level may be named more than
once; `K=FILE:NAME` reads FILE's flutter episodes as the set NAME (the out-of-distribution fast
flutter of tools/severity_map.sh). The set `static_interp` is the static episodes whose λ̄ is not
in Λ_train (the interpolated deflections ±0.125, ±0.375). Intervals are percentile
bootstraps that resample seeds (within each architecture) and episodes (jointly: every run flew
episode k), as tools/ab_bootstrap.py does; a difference to the MLP resamples both arms with the
same episodes. Lost: MaxPE above 25 m or not finite. Markdown on stdout.
"""
import argparse
import csv
import gzip
import re

import numpy as np

LOST_M = 25.0
STATS = ("mean", "q99", "lost")


LAMBDA_TRAIN = (-0.5, -0.25, 0.0, 0.25, 0.5)  # configs/env/default.yaml, env.scenario.lambda_train
PROTOCOLS = ["static", "flutter", "nominal", "fast_flutter", "static_interp"]


def load(path, variants, seeds, actuator="", out=None):
    """{(variant, protocol): {seed: {episode: maxpe}}}, added to `out`; nominal episodes have no
    actuator and are kept whatever `actuator` says. `path` may end in :NAME (flutter read as NAME)."""
    out = {} if out is None else out
    rename = ""
    if ":" in path:
        path, rename = path.rsplit(":", 1)
    with (gzip.open(path, "rt") if path.endswith(".gz") else open(path)) as f:
        for r in csv.DictReader(f):
            m = re.match(r"(.*)_s(\d+)$", r["policy"])
            if not m or m.group(1) not in variants or (seeds and int(m.group(2)) not in seeds):
                continue
            if actuator and r["protocol"] != "nominal" and r["actuator"] != actuator:
                continue
            protos = [rename] if rename and r["protocol"] == "flutter" else [r["protocol"]]
            if not rename and r["protocol"] == "static" and \
                    min(abs(float(r["lam_bar"]) - x) for x in LAMBDA_TRAIN) > 1e-9:
                protos.append("static_interp")
            for proto in protos:
                run = out.setdefault((m.group(1), proto), {}).setdefault(int(m.group(2)), {})
                run[int(r["episode"])] = float(r["maxpe"])
    return out


def matrix(runs):
    """seeds x episodes array of MaxPE over the episodes every seed flew (lost as +inf)."""
    eps = sorted(set.intersection(*(set(r) for r in runs.values())))
    a = np.array([[runs[s][e] for e in eps] for s in sorted(runs)], dtype=float)
    a[~np.isfinite(a)] = np.inf
    return a


def stats(a):
    lost = ~(a <= LOST_M)
    finite = np.where(np.isfinite(a), a, np.nan)
    return np.array([np.nanmean(finite), np.quantile(a, 0.99), 1000.0 * lost.mean()])


def boot(arms, resamples, rng):
    """Percentile draws of stats for each arm, the same episode resample for all arms."""
    n_ep = arms[0].shape[1]
    draws = np.empty((resamples, len(arms), len(STATS)))
    for b in range(resamples):
        ep = rng.integers(0, n_ep, n_ep)
        for k, a in enumerate(arms):
            sd = rng.integers(0, a.shape[0], a.shape[0])
            draws[b, k] = stats(a[np.ix_(sd, ep)])
    return draws


def fmt(x, lo, hi, digits):
    return f"{x:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def compute(specs, variants, seeds=(), protocols=PROTOCOLS[:3], resamples=2000, actuator=""):
    """The map's rows: one per level, set and variant, with intervals and the difference to the
    first variant. `specs` are --level values, K=FILE or K=FILE:NAME."""
    seeds = set(seeds)
    rows = []
    by_level = {}
    for spec in specs:
        level, path = spec.split("=", 1)
        by_level[level] = load(path, set(variants), seeds, actuator, by_level.get(level))
    for level, data in by_level.items():
        for proto in protocols:
            if any((v, proto) not in data for v in variants):
                continue
            arms = [matrix(data[(v, proto)]) for v in variants]
            n_ep = min(a.shape[1] for a in arms)
            arms = [a[:, :n_ep] for a in arms]
            point = np.array([stats(a) for a in arms])
            # one stream per level and set, so a row does not depend on which others are asked for
            rng = np.random.default_rng([20261222, int(level), PROTOCOLS.index(proto)])
            draws = boot(arms, resamples, rng)
            lo, hi = np.quantile(draws, [0.025, 0.975], axis=0)
            dlo, dhi = np.quantile(draws - draws[:, :1, :], [0.025, 0.975], axis=0)
            for k, v in enumerate(variants):
                row = {"level": int(level), "protocol": proto, "variant": v,
                       "seeds": arms[k].shape[0], "episodes": n_ep}
                for j, s in enumerate(STATS):
                    row[s], row[s + "_lo"], row[s + "_hi"] = point[k, j], lo[k, j], hi[k, j]
                    row["d_" + s] = point[k, j] - point[0, j]
                    row["d_" + s + "_lo"], row["d_" + s + "_hi"] = dlo[k, j], dhi[k, j]
                rows.append(row)
    rows.sort(key=lambda r: (protocols.index(r["protocol"]), r["level"], variants.index(r["variant"])))
    return rows


def markdown(rows, variants):
    out = ["| set | level | policy | seeds × episodes | mean MaxPE, m | Q99 MaxPE, m | lost /1000 |"
           " − MLP: mean | − MLP: Q99 | − MLP: lost |",
           "|---|---:|---|---|---|---|---|---|---|---|"]
    for r in rows:
        diff = ["", "", ""] if r["variant"] == variants[0] else [
            fmt(r["d_mean"], r["d_mean_lo"], r["d_mean_hi"], 2),
            fmt(r["d_q99"], r["d_q99_lo"], r["d_q99_hi"], 1),
            fmt(r["d_lost"], r["d_lost_lo"], r["d_lost_hi"], 1)]
        out.append(f"| {r['protocol']} | {r['level']} | {r['variant']} | {r['seeds']} × {r['episodes']} | "
                   f"{fmt(r['mean'], r['mean_lo'], r['mean_hi'], 2)} | "
                   f"{fmt(r['q99'], r['q99_lo'], r['q99_hi'], 1)} | "
                   f"{fmt(r['lost'], r['lost_lo'], r['lost_hi'], 1)} | " + " | ".join(diff) + " |")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--level", action="append", required=True, help="K=episodes.csv[:NAME]")
    ap.add_argument("--variants", default="mlp,film_hc,lora64")
    ap.add_argument("--seeds", default="", help="comma list (default: every seed present)")
    ap.add_argument("--protocols", default="static,flutter,nominal")
    ap.add_argument("--resamples", type=int, default=2000)
    ap.add_argument("--actuator", default="", help="only the failures of this actuator (rudder, ...)")
    ap.add_argument("--csv")
    ap.add_argument("--figure")
    args = ap.parse_args()
    variants = args.variants.split(",")
    protocols = args.protocols.split(",")
    rows = compute(args.level, variants, [int(s) for s in args.seeds.split(",") if s], protocols,
                   args.resamples, args.actuator)
    print(markdown(rows, variants), end="")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    if args.figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        shown = [p for p in ("static", "flutter", "fast_flutter") if p in protocols]
        fig, axes = plt.subplots(2, len(shown), figsize=(5.5 * len(shown), 7), squeeze=False)
        for c, proto in enumerate(shown):
            for r_i, (s, label) in enumerate((("mean", "mean MaxPE, m"), ("q99", "Q99 MaxPE, m"))):
                ax = axes[r_i, c]
                for v in variants:
                    pts = [r for r in rows if r["protocol"] == proto and r["variant"] == v]
                    x = [r["level"] for r in pts]
                    ax.plot(x, [r[s] for r in pts], marker="o", label=v)
                    ax.fill_between(x, [r[s + "_lo"] for r in pts], [r[s + "_hi"] for r in pts],
                                    alpha=0.2)
                ax.set_xticks(sorted({r["level"] for r in rows}))
                ax.set_xlabel("failure-severity level")
                ax.set_ylabel(label)
                ax.set_title(f"{proto} set")
                ax.grid(alpha=0.3)
                ax.legend()
        fig.tight_layout()
        fig.savefig(args.figure, dpi=120)


if __name__ == "__main__":
    main()

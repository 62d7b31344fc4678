#!/usr/bin/python3
"""Flight diagnosis of evaluated episodes: departures, ground contacts and what precedes them.

Usage: tools/diagnose.py EPISODES_CSV [EPISODES_CSV ...] [--label NAME ...] [--pool-seeds]

Reads the per-episode CSVs that `hyperrl eval` writes (episodes.csv, with the flight diagnostics
columns) and prints one Markdown row per (file label, policy, protocol):
  - departures (α above the stall angle for the hold time, or V_r below the 1-g stall speed) and
    ground contacts, per 1000 episodes;
  - MaxPE > 25 m and > 100 m counts, median and mean MaxPE, mean MPE;
  - min V_r over the set and the median of the episodes' min V_r (how slowly the policy flies),
    max α over the set;
  - the along-track regression slopes of e_along on the along-path ground-speed excess
    t̂ᵀṗ − V_nom: across episodes (episode means, set by the steady wind; ≈ 1/k_s = 2 s under the
    nominal-clock law, ≈ 0 when the reference follows the aircraft) and within episodes (the
    median of the per-step slopes, lower because e_along lags a gust by ≈ 1/k_s);
then a second table that splits each set into departed and kept episodes: median peak tailwind
(wind along the path), median max along-track / cross-track / vertical error, median deepest
throttle cut below trim.
--pool-seeds pools policies named <variant>_s<seed> into their variant.

Usage: tools/diagnose.py --training RUN_DIR [RUN_DIR ...]
prints each training run's termination rate (the share of training episodes that ended before the
time limit: 25 m path error, airspeed, ground or a non-finite state) over the last 10 % of its
iterations, and its final rollout return, from progress.csv.

Usage: tools/diagnose.py --discounted GAMMAS LABEL=TRACE,TRACE,... [LABEL=...]
from per-step traces of `hyperrl fly --trace` (eval mode: no 25 m stop), cuts each episode where
training would have ended it (path error > 25 m, or the trace's end) and prints, per label and
discount γ in the comma-separated GAMMAS, the mean discounted return from t = 0 over its traces
and the mean length: what PPO's objective sees of a policy whose episodes end early.
"""
import argparse
import csv
import math
import re
import statistics
import sys
from collections import OrderedDict


def med(xs):
    xs = [x for x in xs if not math.isnan(x)]
    return statistics.median(xs) if xs else math.nan


def f(x, p=2):
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{p}f}"


def load(path, label, pool):
    groups = OrderedDict()
    with open(path) as fh:
        for r in csv.DictReader(fh):
            if "departed" not in r:
                raise SystemExit(f"{path}: no flight diagnostics columns (written by an older "
                                 "hyperrl eval); evaluate again")
            pol = re.sub(r"_s[0-9]+$", "", r["policy"]) if pool else r["policy"]
            groups.setdefault((label, pol, r["protocol"]), []).append(r)
    return groups


def num(r, k):
    return float(r[k])


def between_slope(rs):
    """OLS slope of the episodes' mean e_along on their mean along-path speed excess."""
    pts = [(num(r, "mean_excess"), num(r, "mean_along")) for r in rs]
    pts = [(x, y) for x, y in pts if not (math.isnan(x) or math.isnan(y))]
    if len(pts) < 2:
        return math.nan
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    vx = sum((x - mx) ** 2 for x, _ in pts)
    return sum((x - mx) * (y - my) for x, y in pts) / vx if vx > 0 else math.nan


def training(dirs):
    print("| run | iterations | termination rate (last 10 %) | rollout return (last 10 %) |")
    print("|---|---:|---:|---:|")
    for d in dirs:
        with open(f"{d}/progress.csv") as fh:
            rows = list(csv.DictReader(fh))
        if not rows:
            raise SystemExit(f"{d}/progress.csv: no rows")
        tail = rows[-max(1, len(rows) // 10):]
        tr = [float(r["rollout/termination_rate"]) for r in tail]
        rw = [float(r["rollout/ep_rew_mean"]) for r in tail]
        tr = [x for x in tr if not math.isnan(x)]
        rw = [x for x in rw if not math.isnan(x)]
        print(f"| {d} | {len(rows)} | {f(sum(tr) / len(tr) if tr else math.nan, 3)} "
              f"| {f(sum(rw) / len(rw) if rw else math.nan, 1)} |")


def discounted(gammas, specs):
    gs = [float(g) for g in gammas.split(",")]
    print("| policy | traces | mean length in training (steps) | "
          + " | ".join(f"discounted return, γ = {g}" for g in gs) + " |")
    print("|---|---:|---:|" + "---:|" * len(gs))
    for spec in specs:
        label, _, files = spec.partition("=")
        if not files:
            raise SystemExit(f"diagnose: expected LABEL=TRACE,..., got '{spec}'")
        lengths, rets = [], [[] for _ in gs]
        for path in files.split(","):
            with open(path) as fh:
                rows = list(csv.DictReader(fh))
            rew = [float(r["reward"]) for r in rows]
            pe = [float(r["path_error"]) for r in rows]
            end = next((i + 1 for i, e in enumerate(pe) if e > 25.0), len(rew))
            lengths.append(end)
            for j, g in enumerate(gs):
                rets[j].append(sum(r * g ** t for t, r in enumerate(rew[:end])))
        n = len(lengths)
        print(f"| {label} | {n} | {sum(lengths) / n:.0f} | "
              + " | ".join(f"{sum(x) / n:.1f}" for x in rets) + " |")


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--training":
        training(sys.argv[2:])
        return
    if len(sys.argv) > 3 and sys.argv[1] == "--discounted":
        discounted(sys.argv[2], sys.argv[3:])
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv", nargs="+")
    ap.add_argument("--label", action="append", default=[])
    ap.add_argument("--pool-seeds", action="store_true")
    a = ap.parse_args()
    if a.label and len(a.label) != len(a.csv):
        raise SystemExit("diagnose: give one --label per CSV, or none")
    labels = a.label or a.csv
    groups = OrderedDict()
    for path, label in zip(a.csv, labels):  # files with one label pool their episodes
        for key, rs in load(path, label, a.pool_seeds).items():
            groups.setdefault(key, []).extend(rs)
    print("| set | policy | protocol | episodes | departures /1000 | ground /1000 | MaxPE > 25 m "
          "| MaxPE > 100 m | median MaxPE | mean MaxPE | mean MPE | min V_r | median min V_r "
          "| max α (rad) | along slope across episodes (s) | along slope within (s) |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for (label, pol, proto), rs in groups.items():
        n = len(rs)
        dep = sum(r["departed"] == "1" for r in rs)
        gnd = sum(r["cause"] == "ground" for r in rs)
        maxpe = [num(r, "maxpe") for r in rs]
        mpe = [num(r, "mpe") for r in rs]
        va = [num(r, "min_airspeed") for r in rs if not math.isnan(num(r, "min_airspeed"))]
        al = [num(r, "max_alpha") for r in rs if not math.isnan(num(r, "max_alpha"))]
        print(f"| {label} | {pol} | {proto} | {n} | {1000 * dep / n:.1f} | {1000 * gnd / n:.1f} "
              f"| {sum(m > 25 for m in maxpe)} | {sum(m > 100 for m in maxpe)} "
              f"| {f(statistics.median(maxpe))} | {f(sum(maxpe) / n)} | {f(sum(mpe) / n)} "
              f"| {f(min(va) if va else math.nan)} | {f(med(va))} "
              f"| {f(max(al) if al else math.nan, 3)} "
              f"| {f(between_slope(rs))} | {f(med([num(r, 'along_slope') for r in rs]))} |")
    print("\n| set | policy | protocol | episodes | median peak tailwind (m/s) | median max along "
          "(m) | median max cross (m) | median max vertical (m) | median min n_cmd − n_ref "
          "(rev/s) | median MaxPE (m) |")
    print("|---|---|---|---|---:|---:|---:|---:|---:|---:|")
    for (label, pol, proto), rs in groups.items():
        for name, sub in (("departed", [r for r in rs if r["departed"] == "1"]),
                          ("kept", [r for r in rs if r["departed"] != "1"])):
            if not sub:
                continue
            cols = [med([num(r, k) for r in sub]) for k in
                    ("peak_tailwind", "max_along", "max_cross", "max_vertical", "min_throttle",
                     "maxpe")]
            print(f"| {label} | {pol} | {proto} | {name} {len(sub)} | "
                  + " | ".join(f(c) for c in cols) + " |")


if __name__ == "__main__":
    main()

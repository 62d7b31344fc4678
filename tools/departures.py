#!/usr/bin/python3
"""Departures: episodes whose MaxPE exceeds a threshold (default 100 m), per variant and protocol.

Usage: tools/departures.py EVAL_DIR/episodes.csv [--threshold M]
Reads the per-episode CSV written by `hyperrl eval`; runs `<variant>_s<seed>` are pooled into their
variant (every seed flies the same set). Prints a Markdown table: departures / episodes per protocol,
and the seeds' counts. A departure is an episode the policy lost: the aircraft left the path for good
(evaluation has no 25 m stop), so these episodes dominate the mean and worst-case MaxPE of Table I.
"""
import argparse
import csv
import re
from collections import Counter, OrderedDict

PAPER = ["mlp", "film", "film_hc", "lora8", "lora16", "lora16_hc", "lora32", "lora48", "lora64"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("episodes")
    ap.add_argument("--threshold", type=float, default=100.0)
    a = ap.parse_args()
    bad, total = Counter(), Counter()
    seeds = OrderedDict()  # variant -> run labels
    protocols = []
    with open(a.episodes) as f:
        for r in csv.DictReader(f):
            v = re.sub(r"_s[0-9]+$", "", r["policy"])
            seeds.setdefault(v, [])
            if r["policy"] not in seeds[v]:
                seeds[v].append(r["policy"])
            if r["protocol"] not in protocols:
                protocols.append(r["protocol"])
            total[(v, r["protocol"])] += 1
            if float(r["maxpe"]) > a.threshold:
                bad[(v, r["protocol"])] += 1
                bad[(r["policy"], r["protocol"])] += 1
    order = sorted(seeds, key=lambda v: (PAPER.index(v) if v in PAPER else len(PAPER), v))
    print("| variant | " + " | ".join(f"{p}: MaxPE > {a.threshold:g} m" for p in protocols)
          + " | " + " | ".join(f"{p} per seed" for p in protocols) + " |")
    print("|---|" + "---:|" * len(protocols) + "---|" * len(protocols))
    for v in order:
        cells = [f"{bad[(v, p)]} / {total[(v, p)]}" for p in protocols]
        per = [", ".join(str(bad[(s, p)]) for s in seeds[v]) for p in protocols]
        print(f"| {v} | " + " | ".join(cells) + " | " + " | ".join(per) + " |")


if __name__ == "__main__":
    main()

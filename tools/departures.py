#!/usr/bin/python3
"""Departures: episodes whose MaxPE exceeds a threshold (default 100 m), per variant and protocol.

Usage: tools/departures.py EVAL_DIR/episodes.csv [--threshold M] [--top K]
Reads the per-episode CSV written by `hyperrl eval`; runs `<variant>_s<seed>` are pooled into their
variant (every seed flies the same set). Prints a Markdown table: departures / episodes per protocol,
the seeds' counts and the median MaxPE (the typical episode, which departures do not move); then the K episodes (default 5) lost by the most runs, with the failure of
each protocol's copy of the episode (the sets share wind, gusts and path by index). A departure is an episode the policy lost: the aircraft left the path for good
(evaluation has no 25 m stop), so these episodes dominate the mean and worst-case MaxPE of Table I.
"""
import argparse
import csv
import re
import statistics
from collections import Counter, OrderedDict

PAPER = ["mlp", "film", "film_hc", "lora8", "lora16", "lora16_hc", "lora32", "lora48", "lora64"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("episodes")
    ap.add_argument("--threshold", type=float, default=100.0)
    ap.add_argument("--top", type=int, default=5)
    a = ap.parse_args()
    bad, total, bad_run = Counter(), Counter(), Counter()
    seeds = OrderedDict()  # variant -> run labels
    protocols = []
    maxpe = {}        # (variant, protocol) -> MaxPE of every episode
    lost = Counter()  # (protocol, episode) -> runs that lost it
    failure = {}      # (protocol, episode) -> "actuator λ̄"
    with open(a.episodes) as f:
        for r in csv.DictReader(f):
            v = re.sub(r"_s[0-9]+$", "", r["policy"])
            seeds.setdefault(v, [])
            if r["policy"] not in seeds[v]:
                seeds[v].append(r["policy"])
            if r["protocol"] not in protocols:
                protocols.append(r["protocol"])
            total[(v, r["protocol"])] += 1
            maxpe.setdefault((v, r["protocol"]), []).append(float(r["maxpe"]))
            key = (r["protocol"], int(r["episode"]))
            failure[key] = f"{r['actuator']} {float(r['lam_bar']):+g}"
            if float(r["maxpe"]) > a.threshold:
                lost[key] += 1
                bad[(v, r["protocol"])] += 1
                bad_run[(r["policy"], r["protocol"])] += 1
    order = sorted(seeds, key=lambda v: (PAPER.index(v) if v in PAPER else len(PAPER), v))
    print("| variant | " + " | ".join(f"{p}: MaxPE > {a.threshold:g} m" for p in protocols)
          + " | " + " | ".join(f"{p} per seed" for p in protocols)
          + " | " + " | ".join(f"{p} median MaxPE (m)" for p in protocols) + " |")
    print("|---|" + "---:|" * len(protocols) + "---|" * len(protocols) + "---:|" * len(protocols))
    for v in order:
        cells = [f"{bad[(v, p)]} / {total[(v, p)]}" for p in protocols]
        per = [", ".join(str(bad_run[(s, p)]) for s in seeds[v]) for p in protocols]
        med = [f"{statistics.median(maxpe[(v, p)]):.2f}" if (v, p) in maxpe else "–" for p in protocols]
        print(f"| {v} | " + " | ".join(cells) + " | " + " | ".join(per) + " | " + " | ".join(med) + " |")
    runs = sum(len(s) for s in seeds.values())
    if a.top > 0 and lost:
        print(f"\n| protocol | episode | failure | runs that lost it (of {runs}) |\n|---|---:|---|---:|")
        for (proto, ep), n in sorted(lost.items(), key=lambda kv: (-kv[1], kv[0]))[: a.top * len(protocols)]:
            print(f"| {proto} | {ep} | {failure[(proto, ep)]} | {n} |")


if __name__ == "__main__":
    main()

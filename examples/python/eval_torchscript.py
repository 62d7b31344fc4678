#!/usr/bin/env python3
"""Flies a shipped TorchScript actor (models/*.pt) on one of `hyperrl eval`'s fixed episode sets
through the Python module, and prints its Table I rows (docs/python.md).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/eval_torchscript.py \
        --model models/film_hc.pt --protocol static --episodes 1000
    ./build/src/cli/hyperrl eval models/film_hc.pt --module-forward --protocol static --episodes 1000 --out eval/film_hc_static
    PYTHONPATH=build/python /usr/bin/python3 examples/python/eval_torchscript.py \
        --model models/film_hc.pt --protocol static --episodes 1000 --compare eval/film_hc_static/table1.csv

The actor's forward(obs, lam) returns the action mean; the env clips it to [-1, 1]. The observation
and λ arrays the env returns are views of its buffers, so torch.from_numpy shares them too: no
copy between the simulator and the network.
"""
import argparse
import csv
import os
import sys

import numpy as np
import torch

import hyperrl


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default="models/film_hc.pt", help="TorchScript actor (.pt)")
    ap.add_argument("--protocol", default="static", choices=["static", "flutter", "nominal"])
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--rows", type=int, default=1000, help="episodes flown at once (as eval --rows)")
    ap.add_argument("--threads", type=int, default=2, help="env worker threads")
    ap.add_argument("--config", default=None, help="YAML file with an env: section")
    ap.add_argument("--compare", default=None,
                    help="table1.csv of `hyperrl eval` on the same set: exit 1 unless the rows match")
    ap.add_argument("--tolerance", type=float, default=1e-6, help="m, for --compare")
    args = ap.parse_args()

    torch.set_num_threads(1)
    actor = torch.jit.load(args.model).eval()
    label = os.path.splitext(os.path.basename(args.model))[0]
    rows = min(args.rows, args.episodes)
    env = hyperrl.FlightVecEnv(rows, config=args.config, protocol=args.protocol,
                               episodes=args.episodes, threads=args.threads)
    obs, info = env.reset()
    obs_t, lam_t = torch.from_numpy(obs), torch.from_numpy(info["lam"])  # views, stable buffers
    episodes = []
    with torch.no_grad():
        while not env.all_done:
            action = actor(obs_t, lam_t).numpy()
            _, _, _, _, info = env.step(action)
            episodes += info["episodes"]
    print("%s: %s, %d episodes" % (label, env.episodes, len(episodes)))
    table = hyperrl.summarise(episodes, policy=label, protocol=args.protocol)
    print("| actuator | episodes | mean MPE | mean MaxPE | WC MaxPE | SD | div | dep | ground |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in table:
        print("| %s | %d | %.3f | %.3f | %.3f | %.3f | %d | %d | %d |" % (
            r["actuator"], r["episodes"], r["mpe_mean"], r["maxpe_mean"], r["maxpe_worst"],
            r["maxpe_sd"], r["divergences"], r["departures"], r["ground"]))
    if args.compare:
        with open(args.compare) as f:
            ref = {(r["protocol"], r["actuator"]): r for r in csv.DictReader(f)
                   if r["policy"] == label and r["protocol"] == args.protocol}
        if len(ref) != len(table):
            sys.exit("compare: %s has %d %s rows for %s, this run %d" % (
                args.compare, len(ref), args.protocol, label, len(table)))
        worst = 0.0
        for r in table:
            c = ref[(r["protocol"], r["actuator"])]
            if int(c["episodes"]) != r["episodes"]:
                sys.exit("compare: %s episodes %s vs %d" % (r["actuator"], c["episodes"], r["episodes"]))
            for k in ("mpe_mean", "maxpe_mean", "maxpe_worst", "maxpe_sd"):
                worst = max(worst, abs(float(c[k]) - r[k]))
        print("compare: max |difference| to %s = %.3g m (tolerance %.3g)" % (
            args.compare, worst, args.tolerance))
        if not worst <= args.tolerance:
            sys.exit(1)


if __name__ == "__main__":
    main()

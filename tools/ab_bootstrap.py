#!/usr/bin/python3
"""Paired A/B of two sets of runs that flew the same episodes: per variant and protocol, mean MaxPE,
mean MPE and departures per 1000 of each arm, and arm B − arm A with a 95 % percentile bootstrap
that resamples seeds within each arm and episodes jointly (both arms fly episode k).

    tools/ab_bootstrap.py A_EPISODES_CSV B_EPISODES_CSV --pair mlp=mlp_n256 --pair film_hc=film_hc_n256
        [--seeds 1,2,3] [--resamples 1000]

Departures are the episodes' flag (docs/model.md §8); lost episodes those with MaxPE above 25 m.
The CSVs are `hyperrl eval`'s episodes.csv; runs are named VARIANT_sSEED; --pair A=B names arm A's
variant and arm B's. Markdown on stdout (the A/B tables of docs/notebook/ were made with it).
"""
import argparse
import csv
import random
import re

# an episode is lost when its MaxPE passes the training stop (25 m) or is not finite: the departure
# flag misses losses where α oscillates about the stall angle (docs/model.md §8)
LOST_M = 25.0


def load(path, variants, seeds):
    out = {}
    for r in csv.DictReader(open(path)):
        m = re.match(r"(.*)_s(\d+)$", r["policy"])
        if not m or m.group(1) not in variants or (seeds and int(m.group(2)) not in seeds):
            continue
        run = out.setdefault((m.group(1), r["protocol"]), {}).setdefault(int(m.group(2)), {})
        maxpe = float(r["maxpe"])
        run[int(r["episode"])] = (maxpe, float(r["mpe"]), r["departed"] in ("1", "true"),
                                  not maxpe <= LOST_M)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--pair", action="append", required=True, help="A_VARIANT=B_VARIANT")
    ap.add_argument("--seeds", default="", help="comma-separated seeds to keep (default: all)")
    ap.add_argument("--resamples", type=int, default=1000)
    ap.add_argument("--pool", action="store_true",
                    help="also one row per protocol pooling every pair (seeds resampled within "
                         "each variant, episodes jointly)")
    args = ap.parse_args()
    pairs = [p.split("=", 1) for p in args.pair]
    seeds = {int(s) for s in args.seeds.split(",") if s}
    A = load(args.a, {a for a, _ in pairs}, seeds)
    B = load(args.b, {b for _, b in pairs}, seeds)
    rng = random.Random(1)
    print("| variant | protocol | metric | arm A | arm B | B − A [95 %] |")
    print("|---|---|---|---:|---:|---:|")
    for va, vb in pairs:
        for proto in sorted({p for v, p in A if v == va}):
            a, b = A[(va, proto)], B.get((vb, proto))
            if not b:
                continue
            eps = sorted(set.intersection(*[set(r) for r in list(a.values()) + list(b.values())]))
            for mi, name in ((0, "mean MaxPE"), (1, "mean MPE"), (2, "departures /1000"),
                             (3, "lost (MaxPE > 25 m) /1000")):
                scale = 1000.0 if mi >= 2 else 1.0

                def stat(runs, ss, ep):
                    return scale * sum(runs[s][e][mi] for s in ss for e in ep) / (len(ss) * len(ep))

                sa, sb = sorted(a), sorted(b)
                pa, pb = stat(a, sa, eps), stat(b, sb, eps)
                d = []
                for _ in range(args.resamples):
                    ep = [rng.choice(eps) for _ in eps]
                    d.append(stat(b, [rng.choice(sb) for _ in sb], ep) -
                             stat(a, [rng.choice(sa) for _ in sa], ep))
                d.sort()
                lo, hi = d[int(0.025 * len(d))], d[int(0.975 * len(d)) - 1]
                print("| %s vs %s | %s | %s | %.2f | %.2f | %+.2f [%+.2f, %+.2f] |" %
                      (va, vb, proto, name, pa, pb, pb - pa, lo, hi))
    if args.pool:
        pooled(A, B, pairs, args.resamples, rng)


def pooled(A, B, pairs, resamples, rng):
    """Rows over all pairs at once: every variant's seeds count equally within their arm."""
    for proto in sorted({p for _, p in A}):
        arms = [(A[(va, proto)], B[(vb, proto)]) for va, vb in pairs
                if (va, proto) in A and (vb, proto) in B]
        if not arms:
            continue
        eps = sorted(set.intersection(*[set(r) for a, b in arms for r in list(a.values()) +
                                        list(b.values())]))
        for mi, name in ((1, "mean MPE"), (3, "lost (MaxPE > 25 m) /1000")):
            scale = 1000.0 if mi >= 2 else 1.0

            def stat(side, choice, ep):
                tot, n = 0.0, 0
                for pair, ss in zip(arms, choice):
                    runs = pair[side]
                    tot += sum(runs[s][e][mi] for s in ss for e in ep)
                    n += len(ss) * len(ep)
                return scale * tot / n

            full = [sorted(p[0]) for p in arms], [sorted(p[1]) for p in arms]
            pa, pb = stat(0, full[0], eps), stat(1, full[1], eps)
            d = []
            for _ in range(resamples):
                ep = [rng.choice(eps) for _ in eps]
                ca = [[rng.choice(ss) for _ in ss] for ss in full[0]]
                cb = [[rng.choice(ss) for _ in ss] for ss in full[1]]
                d.append(stat(1, cb, ep) - stat(0, ca, ep))
            d.sort()
            lo, hi = d[int(0.025 * len(d))], d[int(0.975 * len(d)) - 1]
            print("| all %d pairs | %s | %s | %.2f | %.2f | %+.2f [%+.2f, %+.2f] |" %
                  (len(arms), proto, name, pa, pb, pb - pa, lo, hi))


if __name__ == "__main__":
    main()

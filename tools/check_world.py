#!/usr/bin/env python3
"""Checks that a data-parallel run did what one process does (docs/distributed.md).

  check_world.py ONE/checkpoint.pt WORLD/checkpoint.pt [--tol T]

ONE is a single-process run and WORLD a run of the same experiment on several ranks, both after
the same iterations. The collected experience must be identical: the episode records, the next
rollout's first observations (obs0, lam0), every random stream and Adam's step counts, bit for
bit. The network must agree to within `tol` (max |difference|; float summation order differs:
each rank sums its own samples' gradients before the all-reduce adds the ranks'). Exit 1 on any
difference beyond that. Reads the checkpoints with Python's torch, not hyperrl's code. With
--exact, the weights must be identical too (two runs of the same world size).
"""
import argparse
import io
import sys

import torch


def entries(path):
    return torch.jit.load(path).state_dict()


def nested(t):
    """The weights entry: a pickle of the parameter tensors, stored as bytes."""
    return torch.load(io.BytesIO(bytes(t.numpy().tobytes())))


def adam_steps(t):
    """Adam's step count of every parameter (its state is keyed by addresses, so compared sorted)."""
    m = torch.jit.load(io.BytesIO(bytes(t.numpy().tobytes())))
    return sorted(int(c._c.getattr("step")) for _, c in m.state.named_children())


def tensors(x, prefix=""):
    """Every tensor of a nested pickle (dicts, lists, tuples), keyed by its path."""
    out = {}
    if isinstance(x, torch.Tensor):
        out[prefix] = x
    elif isinstance(x, dict):
        for k, v in x.items():
            out.update(tensors(v, f"{prefix}/{k}"))
    elif isinstance(x, (list, tuple)):
        for i, v in enumerate(x):
            out.update(tensors(v, f"{prefix}/{i}"))
    return out


def max_diff(a, b):
    if a.shape != b.shape:
        return float("inf")
    if not a.dtype.is_floating_point:
        return 0.0 if torch.equal(a, b) else float("inf")
    return (a.double() - b.double()).abs().max().item() if a.numel() else 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("one")
    ap.add_argument("world")
    ap.add_argument("--tol", type=float, default=1e-5)
    ap.add_argument("--exact", action="store_true", help="weights identical (tol 0)")
    a = ap.parse_args()
    if a.exact:
        a.tol = 0.0
    one, world = entries(a.one), entries(a.world)
    bad = []
    # identical: the experience and the random streams
    for k in ("counters", "row_rng", "shuffle_rng", "episodes", "obs0", "lam0"):
        if (k in one) != (k in world):
            bad.append(f"{k}: in only one checkpoint")
            continue
        if k not in one:
            continue
        same = one[k].shape == world[k].shape and torch.equal(one[k], world[k])
        print(f"{k:12s} {'identical' if same else 'DIFFERENT'} {tuple(one[k].shape)}")
        if not same:
            bad.append(f"{k} differs")
    ranks = [int(c["world_size"][0]) if "world_size" in c else 1 for c in (one, world)]
    print(f"world        {ranks[0]} and {ranks[1]} rank(s)")
    steps = adam_steps(one["optimizer"]), adam_steps(world["optimizer"])
    print(f"adam steps   {'identical' if steps[0] == steps[1] else 'DIFFERENT'} {sorted(set(steps[0]))}")
    if steps[0] != steps[1]:
        bad.append("Adam took a different number of steps")
    # within tol: the network
    for k in ("weights",):
        x, y = tensors(nested(one[k])), tensors(nested(world[k]))
        if set(x) != set(y):
            bad.append(f"{k}: different entries")
            continue
        worst = max((max_diff(x[j], y[j]), j) for j in x)
        scale = max(x[j].abs().max().item() for j in x if x[j].dtype.is_floating_point and x[j].numel())
        print(f"{k:12s} {len(x)} tensors, max |diff| {worst[0]:.3g} (at {worst[1]}; largest |value| {scale:.3g})")
        if not worst[0] <= a.tol:
            bad.append(f"{k}: max |diff| {worst[0]:.3g} at {worst[1]} > tol {a.tol:g}")
    for b in bad:
        print("check_world: FAIL:", b, file=sys.stderr)
    if not bad:
        print(f"check_world: OK (experience identical, weights within {a.tol:g})")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

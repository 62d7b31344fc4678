#!/usr/bin/env python3
"""Env-steps/s of hyperrl.FlightVecEnv driven from Python against `hyperrl bench env` on the same
settings (N rows, threads, random actions U[-a, a] cycled from 8 pre-drawn batches, warm-up
steps untimed), interleaved and repeated; prints the medians and their ratio (docs/python.md).

    /usr/bin/python3 tools/bench_python.py build [--envs 4096] [--threads 1 2] [--repeats 3]
"""
import argparse
import re
import statistics
import subprocess
import sys
import time

import numpy as np


def python_rate(hyperrl, n, threads, steps, warmup, amplitude):
    env = hyperrl.FlightVecEnv(n, threads=threads)
    rng = np.random.default_rng(1)
    acts = [rng.uniform(-amplitude, amplitude, (n, 4)).astype(np.float32) for _ in range(8)]
    env.reset()
    for k in range(warmup):
        env.step(acts[k % 8])
    t0 = time.perf_counter()
    for k in range(steps):
        env.step(acts[k % 8])
    return n * steps / (time.perf_counter() - t0)


def cli_rate(binary, n, threads, steps, warmup, amplitude):
    out = subprocess.run([binary, "bench", "env", "--envs", str(n), "--threads", str(threads),
                          "--steps", str(steps), "--warmup", str(warmup), "--amplitude",
                          str(amplitude)], capture_output=True, text=True, check=True).stdout
    return float(re.search(r"([0-9.]+) M env-steps/s", out).group(1)) * 1e6


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("build", help="the build directory (holds python/ and src/cli/hyperrl)")
    ap.add_argument("--envs", type=int, default=4096)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--warmup", type=int, default=30)
    ap.add_argument("--amplitude", type=float, default=0.3)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    sys.path.insert(0, args.build + "/python")
    import hyperrl
    binary = args.build + "/src/cli/hyperrl"
    for th in args.threads:
        py, cli = [], []
        for _ in range(args.repeats):  # interleaved, so drift on a shared machine hits both
            cli.append(cli_rate(binary, args.envs, th, args.steps, args.warmup, args.amplitude))
            py.append(python_rate(hyperrl, args.envs, th, args.steps, args.warmup, args.amplitude))
        p, c = statistics.median(py), statistics.median(cli)
        print("N = %d, threads = %d: Python %.2f M env-steps/s, hyperrl bench env %.2f M/s, "
              "ratio %.3f (medians of %d)" % (args.envs, th, p / 1e6, c / 1e6, p / c, args.repeats))


if __name__ == "__main__":
    main()

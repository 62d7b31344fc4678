#!/usr/bin/env bash
# `hyperrl --help` lists the subcommands; `--version` prints the version.
set -eu
bin=$1
help=$("$bin" --help)
for sub in config train eval report export fly info trim bench turbulence simulate autopilot; do
  grep -qE "^\s+$sub\b" <<<"$help" || { echo "subcommand '$sub' missing from --help"; exit 1; }
done
"$bin" --version | grep -qE '^hyperrl [0-9]+\.[0-9]+\.[0-9]+$'
# bench train: a throughput line and the stage split, whose shares add up to the iteration
out=$("$bin" bench train --iterations 2 --warmup 0 --set ppo.n_envs=8 --set ppo.n_steps=32 \
  --set ppo.batch_size=64 2> /dev/null)
grep -qE '^  [0-9]+ env-steps/s, [0-9.]+ s per iteration of 256 steps' <<<"$out" ||
  { echo "bench train: no throughput line in: $out"; exit 1; }
awk '/^  (rollout|inference|gae|update|other) / { s += $(NF - 1) } END { exit !(s > 99 && s < 101) }' \
  <<<"$out" || { echo "bench train: the stage shares do not add up to 100 %: $out"; exit 1; }
echo "2 passed, 0 failed"

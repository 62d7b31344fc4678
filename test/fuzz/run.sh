#!/usr/bin/env bash
# run.sh FUZZER TARGET SRC SECONDS OUT: one libFuzzer run of TARGET for SECONDS, on a corpus made
# of its seeds (test/fuzz/seeds.txt) and its found inputs (test/data/fuzz/TARGET/). Exit 0 when no
# crash was found; otherwise the crash input is under OUT/crashes/ and this prints what to do.
set -euo pipefail
fuzzer=$1 target=$2 src=$3 seconds=$4 out=$5
corpus=$out/corpus/$target
mkdir -p "$corpus" "$out/crashes"
cd "$src"
while read -r t pattern; do
  [ "$t" = "$target" ] || continue
  for f in $pattern; do [ -f "$f" ] && cp "$f" "$corpus/"; done
done < <(grep -v '^#' test/fuzz/seeds.txt)
if [ -d "test/data/fuzz/$target" ]; then cp test/data/fuzz/"$target"/* "$corpus/"; fi
# -rss_limit_mb: LibTorch's loaders are heavy; -max_len: the largest seed (a weights file) fits.
# -seed: fixed (HYPERRL_FUZZ_SEED, default 1), so a short run mutates the same inputs on every
# machine and a failure found by CI is found again here; HYPERRL_FUZZ_SEED=0 draws a random one.
if "$fuzzer" -max_total_time="$seconds" -seed="${HYPERRL_FUZZ_SEED:-1}" -rss_limit_mb=4096 \
  -max_len=262144 -timeout=20 \
  -print_final_stats=1 -artifact_prefix="$out/crashes/$target-" "$corpus" 2> "$out/$target.log"; then
  grep -E '^stat::number_of_executed_units|^#[0-9]+.*DONE' "$out/$target.log" | tail -2
  echo "fuzz $target: no crash in ${seconds} s"
else
  tail -40 "$out/$target.log"
  echo "fuzz $target: CRASH; keep the input as a regression fixture:"
  ls "$out/crashes/$target-"* 2> /dev/null | sed "s|^|  cp |; s|\$| $src/test/data/fuzz/$target/|"
  exit 1
fi

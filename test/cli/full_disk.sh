#!/usr/bin/env bash
# A full disk never yields a success exit or a damaged earlier file. The disk is made
# "full" for one command by a file-size limit (ulimit -f, with SIGXFSZ ignored, so write(2) fails
# with EFBIG exactly where ENOSPC would fail it): every writer must report the failure, exit
# non-zero, print no success line, and leave the files of the earlier run byte for byte as they were.
set -u
source "$(dirname "$0")/common.sh"
# full KIB CMD...: CMD with every file it writes limited to KIB KiB
full() {
  local kib=$1
  shift
  (ulimit -f "$kib"; trap '' XFSZ; exec "$@")
}
# check NAME DIR WANT CMD...: CMD fails naming WANT, prints no success line, DIR's files unchanged
# (--resume appends to progress.csv, whose cut-back on failure fs_test checks, and rewrites
# config.yaml with its overrides, checked for wholeness below)
check() {
  local name=$1 dir=$2 want=$3
  shift 3
  n=$((n + 1))
  local before after out rc
  before=$(cd "$dir" && find . -type f ! -name .lock ! -name progress.csv ! -name config.yaml |
    sort | xargs sha256sum)
  out=$("$@" 2>&1)
  rc=$?
  after=$(cd "$dir" && find . -type f ! -name .lock ! -name progress.csv ! -name config.yaml |
    sort | xargs sha256sum)
  local why=""
  [ "$rc" -eq 0 ] && why="exit 0"
  grep -qF -- "$want" <<<"$out" || why="$why; no '$want' in the output"
  grep -qE "$success" <<<"$out" && why="$why; a success line after the failure"
  [ "$before" = "$after" ] || why="$why; earlier files changed"
  find "$dir" -name '*.tmp.*' | grep -q . && why="$why; temporary files left"
  if [ -n "$why" ]; then
    echo "FAIL $name:$why"; echo "$out" | tail -3; fail=$((fail + 1))
  else
    echo "ok   $name"
  fi
}
# What each command prints when it succeeds (train, export, turbulence; eval's table and its
# "[eval] wrote"). Every first, successful run below must match it, so its absence means something.
success='^(trained |exported |wrote |\[eval\] wrote |\| policy \|)'
first() {  # first NAME CMD...: CMD succeeds and prints a success line
  local name=$1 out
  shift
  if ! out=$("$@" 2>&1) || ! grep -qE "$success" <<<"$out"; then
    echo "FAIL: the first $name (or its success line)"; echo "$out" | tail -3; exit 1
  fi
}
tr=("$bin" train --set run.out_dir="$tmp/runs" --set run.name=r --set ppo.total_timesteps=4096
    --set ppo.n_steps=64 --set ppo.n_envs=16)
first training "${tr[@]}"
run=$tmp/runs/r
check "train --resume on a full disk" "$run" "File too large" \
  full 16 "${tr[@]}" --resume "$run" --set ppo.total_timesteps=8192
n=$((n + 1))
if "$bin" config "$run/config.yaml" > /dev/null 2>&1; then
  echo "ok   config.yaml is whole"
else
  echo "FAIL config.yaml is damaged"; fail=$((fail + 1))
fi
# the run still resumes and finishes once the disk has room again
n=$((n + 1))
if "${tr[@]}" --resume "$run" --set ppo.total_timesteps=8192 > /dev/null 2>&1; then
  echo "ok   the run resumes after the full disk"
else
  echo "FAIL the run does not resume after the full disk"; fail=$((fail + 1))
fi
ev=("$bin" eval "$src/models/mlp.weights" --protocol static --episodes 40 --rows 4 --out "$tmp/ev")
first evaluation "${ev[@]}"
check "eval on a full disk" "$tmp/ev" "File too large" full 4 "${ev[@]}" --seed 9
first export "$bin" export "$run" --out "$tmp/ex/p.pt"
first turbulence "$bin" turbulence --seconds 600 --out "$tmp/ex/p.pt.json"
check "export on a full disk" "$tmp/ex" "File too large" full 8 "$bin" export "$run" --out "$tmp/ex/p.pt"
check "turbulence on a full disk" "$tmp/ex" "File too large" \
  full 8 "$bin" turbulence --seconds 600 --out "$tmp/ex/p.pt.json"
finish

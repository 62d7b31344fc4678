#!/usr/bin/env bash
# Golden replay of the flight env (docs/model.md §4, §6, §7, §8): the hidden recorder test writes
# a trajectory of the current env, then tools/env_replay.py recomputes every observation and reward
# from the equations and fails on a mismatch.
# Usage: test/env/replay.sh <hyperrl_tests binary> <source dir>
set -euo pipefail
tests=$1
src=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir/dense" "$dir/sparse"
HYPERRL_REPLAY_OUT=$dir "$tests" "[.env_replay]" --reporter compact
/usr/bin/python3 "$src/tools/env_replay.py" "$dir/dense" "$dir/sparse"

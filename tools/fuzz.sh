#!/usr/bin/env bash
# tools/fuzz.sh [SECONDS] [ctest args...]: builds the libFuzzer targets with clang 14 (preset
# "fuzz": build-fuzz/, ASan + UBSan) and runs each for SECONDS (default 30) on its seed corpus
# (test/fuzz/seeds.txt plus test/data/fuzz/<target>/). A crash fails its test and prints the
# input to keep as a regression fixture in test/data/fuzz/<target>/ (docs/hardening.md).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
[ $# -gt 0 ] && shift
command -v clang++-14 > /dev/null || { echo "tools/fuzz.sh: needs clang-14 and libclang-rt-14-dev (tools/install_deps.sh)" >&2; exit 2; }
cxxflags=${CXXFLAGS:-}
export CXXFLAGS="${cxxflags//-Werror/}"
cmake --preset fuzz -DHYPERRL_FUZZ_SECONDS="$seconds" > /dev/null
cmake --build build-fuzz -j2 --target fuzz_targets
export ASAN_OPTIONS=detect_leaks=0
ctest --test-dir build-fuzz -L fuzz --output-on-failure "$@"

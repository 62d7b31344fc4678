#!/usr/bin/env bash
# clang-format over the C++ sources. `tools/format.sh` rewrites in place; `tools/format.sh --check`
# only reports files that differ (non-zero exit if any).
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.h' '*.cpp' '*.h.in')
if [ "${1:-}" = "--check" ]; then
  bad=0
  for f in "${files[@]}"; do
    if ! diff -q <(clang-format "$f") "$f" >/dev/null; then echo "needs formatting: $f"; bad=1; fi
  done
  exit $bad
fi
clang-format -i "${files[@]}"

#!/usr/bin/env bash
# Runs `hyperrl config` on every invalid fixture: it must exit non-zero (2, a user error, not a
# crash) and print exactly the message stored next to the fixture in NAME.expected.
set -u
bin=$(realpath "$1")
dir=$2
cd "$dir" || exit 1
fail=0
n=0
for f in *.yaml; do
  n=$((n + 1))
  exp="${f%.yaml}.expected"
  args=()
  [ -f "${f%.yaml}.args" ] && read -r -a args < "${f%.yaml}.args"
  out=$("$bin" config "$f" "${args[@]}" 2>&1)
  rc=$?
  if [ "$rc" -ne 2 ]; then
    echo "FAIL $f: exit code $rc, expected 2"; fail=$((fail + 1)); continue
  fi
  if [ "$out" != "$(cat "$exp")" ]; then
    echo "FAIL $f: message differs"; diff <(echo "$out") "$exp"; fail=$((fail + 1)); continue
  fi
  echo "ok   $f"
done
echo "$((n - fail)) passed, $fail failed"
[ "$fail" -eq 0 ]

# Sourced by the CLI test scripts: `script BIN SRC` gives $bin and $src (absolute), a temporary
# folder $tmp removed on exit, and the counters $n (cases) and $fail; `finish` prints the tally
# and exits non-zero when a case failed.
bin=$(realpath "$1")
src=$(realpath "$2")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0 n=0
finish() {
  echo "$((n - fail)) passed, $fail failed"
  [ "$fail" -eq 0 ]
}

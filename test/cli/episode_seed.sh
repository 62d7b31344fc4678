#!/usr/bin/env bash
# `--seed` picks the episode set: `fly` and `eval` fly other episodes under another seed, and the
# default is env.eval_seed (20240601). Policies that fly side by side (eval --threads 2, one policy
# per thread) give every file one policy after another on the env's threads gives (--threads 1).
set -eu
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if [ "$1" = ok ]; then :; else echo "FAILED: $2"; fail=1; fi; }

fly() { "$bin" fly "$src/models/mlp.weights" --scenario static --episode 3 "$@" | head -2; }
d=$(fly)
e=$(fly --seed 20240601)
o=$(fly --seed 7)
[ "$d" = "$e" ] && check ok "" || check no "fly: the default seed is not env.eval_seed"
[ "$d" != "$o" ] && check ok "" || check no "fly --seed 7 flew the same episode as the default"

ev() { "$bin" eval "$src/models/mlp.weights" --protocol static --episodes 3 --rows 3 --no-traces --out "$tmp/$1" "${@:2}" > /dev/null 2>&1; }
ev a
ev b --seed 20240601
ev c --seed 7
cmp -s "$tmp/a/episodes.csv" "$tmp/b/episodes.csv" && check ok "" || check no "eval: the default seed is not env.eval_seed"
cmp -s "$tmp/a/episodes.csv" "$tmp/c/episodes.csv" && check no "eval --seed 7 gave the same episodes" || check ok ""
[ -s "$tmp/c/episodes.csv" ] && check ok "" || check no "eval --seed 7 wrote no episodes"

three() {
  "$bin" eval "$src/models/mlp.weights" "$src/models/film_hc.weights" "$src/models/lora16.weights" \
    --protocol static,flutter --episodes 12 --rows 5 --out "$tmp/$1" "${@:2}" > /dev/null 2>&1
}
three one --threads 1
three two --threads 2
diff -r "$tmp/one" "$tmp/two" > /dev/null && check ok "" ||
  check no "eval: three policies side by side (--threads 2) differ from one after another"
[ "$(cut -d, -f1 "$tmp/two/episodes.csv" | uniq | tr '\n' ' ')" = "policy mlp film_hc lora16 " ] &&
  check ok "" || check no "eval: episodes.csv does not list the policies in the order given"
[ $fail = 0 ] && echo "7 passed, 0 failed"
exit $fail

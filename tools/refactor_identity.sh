#!/usr/bin/env bash
# Byte-identity check for refactors: the quick experiment shortened to 200 k steps, then a
# 100-episode static + flutter evaluation of its final policy. Prints the sha256 of progress.csv
# (timing columns dropped: time/fps, time/time_elapsed and timing/* vary run to run), policy.weights,
# best.weights, episodes.csv, table1.csv and the worst-case traces.
# Usage, from the repository root: tools/refactor_identity.sh [BUILD_DIR]. Run it before and after a
# change that must not change results, and compare the hashes (they hold on one machine and build).
set -euo pipefail
B=${1:-build}
bin=$B/src/cli/hyperrl
out=$(mktemp -d -t hyperrl_ident.XXXXXX)
"$bin" train experiments/quick.yaml --set ppo.total_timesteps=200000 --set run.out_dir=$out --set run.name=q > $out/train.log 2>&1 || { cat $out/train.log; exit 1; }
"$bin" eval $out/q --protocol static,flutter --episodes 100 --rows 100 --out $out/eval > $out/eval.log 2>&1 || { cat $out/eval.log; exit 1; }
/usr/bin/python3 - "$out/q/progress.csv" > $out/progress_notime.csv <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
keep = [i for i, c in enumerate(rows[0]) if c not in ("time/fps", "time/time_elapsed") and not c.startswith("timing/")]
for r in rows: print(",".join(r[i] for i in keep))
PY
cd $out
sha256sum progress_notime.csv q/policy.weights q/best.weights eval/episodes.csv eval/table1.csv eval/traces/*.csv | sed "s|$out/||"
wc -l < q/progress.csv | sed 's/^/progress rows: /'
echo "run dir: $out"

#!/usr/bin/env bash
# The environment A/Bs of the environment-v2 diagnosis (docs/notebook/): trains MLP and FiLM + HC with the
# defaults and with each change undone on its own, evaluates every row on the nominal, static and
# flutter sets in the environment it was trained in, and prints the diagnosis of each row.
#   tools/env_ab.sh [--out DIR] [--seeds-default K] [--seeds-ab K] [--jobs J] [--rows a,b,...]
#                   [--variants mlp,film_hc]
# Rows: default (the current defaults: progress law, airspeed filter 0.5 s, throttle-rate weight
# 10, stall-margin barrier k_V 0.5) | nomargin (the defaults before the stall margin: k_V 0) |
# stall002, stall01 (k_V 0.02, 0.1) | stallalpha (the default plus the experimental α margin from
# 0.12 rad) | v2base (environment v2's first defaults: blend law, raw airspeed, every rate weight 1)
# and, each on top of v2base as it was measured: clock, progress, airspeed, blend (that virtual-vehicle law) |
# nofloor (no thrust floor, full throttle range) | raw (rate penalty in rad and rev/s, k4 = 0.002) |
# old (the first reproduction's environment: clock law, no floor, full throttle range, Dryden at
# 50 m, no ground) | throttle10 (throttle-rate weight 10) | blendfilter (throttle10 + airspeed
# filter 0.5 s) | sigma05 (progress law, airspeed noise σ 0.5 m/s).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=env_ab seeds_default=3 seeds_ab=2 jobs=2 rows=default,clock,nofloor,raw variants=mlp,film_hc
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    --seeds-default) seeds_default=$2; shift 2 ;;
    --seeds-ab) seeds_ab=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --rows) rows=$2; shift 2 ;;
    --variants) variants=$2; shift 2 ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "env_ab: unknown option $1" >&2; exit 2 ;;
  esac
done
row_sets() {
  case "$1" in
    default) return ;;
    nomargin) echo "env.reward.stall_margin_weight=0"; return ;;
    stall002) echo "env.reward.stall_margin_weight=0.02"; return ;;
    stall01) echo "env.reward.stall_margin_weight=0.1"; return ;;
    stallalpha) echo "env.experimental.reward.stall_margin_alpha_rad=0.12"; return ;;
  esac
  # the rows measured before the stall margin existed: without it
  echo "env.reward.stall_margin_weight=0"
  echo "env.experimental.virtual_vehicle.law=blend"
  echo "env.noise.airspeed_filter_s=0"
  echo "env.reward.rate_weights=[1, 1, 1, 1]"
  case "$1" in
    v2base) ;;
    clock | progress | airspeed | blend) echo "env.experimental.virtual_vehicle.law=$1" ;;
    nofloor) echo "env.aircraft_set=[propulsion.brake_CDA=0, propulsion.n_valid_min=0]" ;;
    old)
      echo "env.experimental.virtual_vehicle.law=clock"
      echo "env.aircraft_set=[propulsion.brake_CDA=0, propulsion.n_valid_min=0]"
      echo "env.dryden.altitude_m=50"
      echo "env.termination.ground=false" ;;
    raw) echo "env.reward.rate_units=raw"; echo "env.reward.k4=0.002" ;;
    throttle10) echo "env.reward.rate_weights=[1, 1, 1, 10]" ;;
    blendfilter) echo "env.reward.rate_weights=[1, 1, 1, 10]"; echo "env.noise.airspeed_filter_s=0.5" ;;
    sigma05) echo "env.experimental.virtual_vehicle.law=progress"; echo "env.noise.airspeed_mps=0.5" ;;
  esac
}
IFS=, read -r -a row_list <<<"$rows"
for r in "${row_list[@]}"; do  # every row known before anything trains
  case "$r" in
    default | nomargin | stall002 | stall01 | stallalpha | v2base | clock | progress | airspeed | \
      blend | nofloor | old | raw | throttle10 | blendfilter | sigma05) ;;
    *) echo "env_ab: unknown row $r" >&2; exit 2 ;;
  esac
done
for r in "${row_list[@]}"; do
  sets=()
  while IFS= read -r s; do [ -n "$s" ] && sets+=(--set "$s"); done < <(row_sets "$r")
  seeds=$seeds_ab
  [ "$r" = default ] && seeds=$seeds_default
  "$root/tools/reproduce_paper.sh" --variants "$variants" --seeds "$seeds" --jobs "$jobs" \
    --protocols nominal,static,flutter --out "$out/$r" "${sets[@]}"
done
for r in "${row_list[@]}"; do labels+=(--label "$r"); csvs+=("$out/$r/eval/episodes.csv"); done
/usr/bin/python3 "$root/tools/diagnose.py" --pool-seeds "${csvs[@]}" "${labels[@]}" | tee "$out/diagnosis.md"

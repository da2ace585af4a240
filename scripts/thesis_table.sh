#!/usr/bin/env bash
# Runs the thesis's four ROS scenarios on both backends and prints the
# markdown table of settle time and steady RMS error per follower that the
# README shows. Usage: scripts/thesis_table.sh [OUT_ROOT]   (needs jq)
set -euo pipefail
cd "$(dirname "$0")/.."
APP=./build/apps/formsim/formsim
ROOT=${1:-out/thesis}
echo "| scenario | follower | kinematic: settle [s] | kinematic: steady RMS [mm] | ode: settle [s] | ode: steady RMS [mm] | ode: min clearance [m] |"
echo "|---|---|---|---|---|---|---|"
for s in seed_rounded_lyapunov seed_s_lyapunov seed_rounded_fl seed_s_fl; do
  for b in kinematic ode; do
    "$APP" "config/$s.ini" --quiet --set "scenario.backend=$b" \
      --set output.plots=false --out "$ROOT/$s.$b" >/dev/null
  done
  jq -r --slurpfile o "$ROOT/$s.ode/summary.json" --arg s "$s" '
    .followers as $k | $o[0].followers as $d |
    range(0; $k | length) as $i |
    def f(x): if x == null then "never" else (x * 100 | round / 100 | tostring) end;
    def mm(x): if x == null then "-" else (x * 1000 * 10 | round / 10 | tostring) end;
    "| \($s) | \($k[$i].name) | \(f($k[$i].settle_time_s)) | \(mm($k[$i].steady_rms_error_m)) | \(f($d[$i].settle_time_s)) | \(mm($d[$i].steady_rms_error_m)) | \(f($d[$i].min_clearance_m)) |"
  ' "$ROOT/$s.kinematic/summary.json"
done

#!/usr/bin/env bash
# The plots' share of a whole formsim run's wall time: N pairs of runs, in
# turn with every output and with [output] plots = false, each pair's share
# (on - off) / on; prints the median and quartiles of the pairs' shares and
# the best wall time of each kind. Pairs taken in turn make a slow spell of
# the machine hit both kinds alike.
#   bench/plots_share.sh N formsim CONFIG [ARGS...]
# e.g. the default scenario:
#   bench/plots_share.sh 31 ./build/apps/formsim/formsim \
#     config/seed_rounded_lyapunov.ini
set -euo pipefail
n=$1 app=$2 cfg=$3
shift 3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
: >"$tmp/pairs"
for ((i = 0; i < n; i++)); do
  /usr/bin/time -o "$tmp/on" -f "%e" "$app" "$cfg" --quiet --out "$tmp/a" \
    "$@" >/dev/null 2>&1 || true
  /usr/bin/time -o "$tmp/off" -f "%e" "$app" "$cfg" --quiet --out "$tmp/b" \
    --set output.plots=false "$@" >/dev/null 2>&1 || true
  echo "$(cat "$tmp/on") $(cat "$tmp/off")" >>"$tmp/pairs"
done
awk '{ print 100 * ($1 - $2) / $1 }' "$tmp/pairs" | sort -g >"$tmp/shares"
q() { sed -n "$(($1))p" "$tmp/shares"; }
best_on=$(awk '{ print $1 }' "$tmp/pairs" | sort -g | head -1)
best_off=$(awk '{ print $2 }' "$tmp/pairs" | sort -g | head -1)
awk -v m="$(q n/2+1)" -v a="$(q n/4+1)" -v b="$(q 3*n/4+1)" -v n="$n" \
  -v bo="$best_on" -v bf="$best_off" 'BEGIN {
  printf "plots share: median %.1f %% (quartiles %.1f, %.1f) of %d pairs; best wall %.2f s with plots, %.2f s without\n",
         m, a, b, n, bo, bf }'

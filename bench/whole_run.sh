#!/usr/bin/env bash
# The whole formsim process, wall clock from start to exit (GNU time), N runs
# of one command line; prints each run and the best and median wall time and
# real-time factor.
#   bench/whole_run.sh N SIM_SECONDS formsim ARGS...
# e.g. the default scenario with every output on:
#   bench/whole_run.sh 5 200 ./build/apps/formsim/formsim \
#     config/seed_rounded_lyapunov.ini --quiet --out /tmp/wr
set -euo pipefail
n=$1 sim=$2
shift 2
walls=()
log=$(mktemp)
trap 'rm -f "$log"' EXIT
for ((i = 0; i < n; i++)); do
  /usr/bin/time -o "$log" -f "%e %U %S" "$@" >/dev/null 2>&1 || true
  read -r wall user sys <"$log"
  walls+=("$wall")
  echo "run $((i + 1)): wall $wall s, user $user s, sys $sys s"
done
sorted=($(printf '%s\n' "${walls[@]}" | sort -g))
best=${sorted[0]}
median=${sorted[$((n / 2))]}
awk -v b="$best" -v m="$median" -v s="$sim" -v n="$n" 'BEGIN {
  printf "best %.2f s (%.0fx real time), median %.2f s (%.0fx) of %d runs\n",
         b, s / b, m, s / m, n }'

#!/usr/bin/env bash
# formsim-sweep end to end: sweep_e2e.sh MODE SWEEP_BINARY SOURCE_DIR [MPIEXEC]
#   cli     bad input: exit 2, message naming the study file and key (or
#           --jobs beyond its cap), no run
#   resume  a sweep killed (SIGKILL, process group) after a few runs and run
#           again gives the same results.csv (and report) as a straight run
#   mpi     mpirun -np 2 gives the same results.csv as the local runner
# Exit 77: skipped (ctest SKIP_RETURN_CODE).
set -u
mode=$1 sweep=$2 src=$3 mpiexec=${4:-}
study=$src/tests/data/sweep_small.ini
tmp=$(mktemp -d "${TMPDIR:-/tmp}/formsim_sweep_e2e.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

case $mode in
cli)
  "$sweep" "$src/tests/data/sweep_bad_key.ini" --out "$tmp/bad" 2> "$tmp/err"
  rc=$?
  cat "$tmp/err"
  [ $rc -eq 2 ] || fail "bad grid key: exit $rc, expected 2"
  grep -q "sweep_bad_key.ini: \[grid\] link.position_noise_mm" "$tmp/err" ||
    fail "message does not name the study file, section and key"
  [ ! -e "$tmp/bad" ] || fail "the output directory was created"
  "$sweep" "$study" --jobs 0 --out "$tmp/j0" 2> "$tmp/err"; rc=$?
  [ $rc -eq 2 ] || fail "--jobs 0: exit $rc, expected 2"
  "$sweep" "$study" --jobs 257 --out "$tmp/j257" 2> "$tmp/err"; rc=$?
  [ $rc -eq 2 ] || fail "--jobs 257: exit $rc, expected 2"
  grep -q "^formsim-sweep: error: --jobs: '257': .* 1 to 256" "$tmp/err" ||
    fail "--jobs 257: the message does not name --jobs and its cap"
  [ ! -e "$tmp/j257" ] || fail "--jobs 257: the output directory was created"
  "$sweep" "$tmp/absent.ini" 2> "$tmp/err"; rc=$?
  [ $rc -eq 2 ] || fail "missing study: exit $rc, expected 2"
  grep -q "absent.ini" "$tmp/err" || fail "missing study not named"
  ;;
resume)
  "$sweep" "$study" --jobs 2 --out "$tmp/straight" -q || fail "straight run"
  # Interrupted: one job, killed with its children once 3 runs are done.
  setsid "$sweep" "$study" --jobs 1 --out "$tmp/resumed" -q &
  pid=$!
  for _ in $(seq 1 600); do
    n=$(find "$tmp/resumed/runs" -name result.json 2>/dev/null | wc -l)
    [ "$n" -ge 3 ] && break
    sleep 0.02
  done
  kill -KILL -- "-$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  [ ! -e "$tmp/resumed/results.csv" ] || fail "killed too late: the sweep had finished"
  done_before=$(find "$tmp/resumed/runs" -name result.json | wc -l)
  echo "killed after $done_before of 12 runs"
  "$sweep" "$study" --jobs 2 --out "$tmp/resumed" > "$tmp/log" || fail "restart"
  tail -1 "$tmp/log"
  skipped=$(sed -n 's/.*(\([0-9]*\) already done.*/\1/p' "$tmp/log")
  [ "$skipped" = "$done_before" ] ||
    fail "restart skipped '$skipped' runs, $done_before were finished"
  [ "$skipped" -gt 0 ] && [ "$skipped" -lt 12 ] || fail "not a partial sweep"
  for f in results.csv report.csv report.md; do
    cmp "$tmp/straight/$f" "$tmp/resumed/$f" || fail "$f differs"
  done
  [ "$(wc -l < "$tmp/straight/results.csv")" -eq 13 ] || fail "not 12 rows"
  # A third time: nothing to run, same bytes.
  "$sweep" "$study" --out "$tmp/resumed" > "$tmp/log" || fail "rerun"
  grep -q "(12 already done, 0 run)" "$tmp/log" || fail "rerun ran again"
  cmp "$tmp/straight/results.csv" "$tmp/resumed/results.csv" || fail "rerun differs"
  ;;
mpi)
  [ -n "$mpiexec" ] || { echo "built without MPI: skipped"; exit 77; }
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  "$sweep" "$study" --jobs 2 --out "$tmp/local" -q || fail "local run"
  "$mpiexec" -np 2 --oversubscribe "$sweep" "$study" --out "$tmp/mpi" \
    > "$tmp/log" 2>&1 || { cat "$tmp/log"; fail "mpirun"; }
  tail -1 "$tmp/log"
  grep -q '^\[rank 1\] \[' "$tmp/log" || fail "rank 1 ran nothing"
  grep -q '^\[rank 0\] \[' "$tmp/log" || fail "rank 0 ran nothing"
  for f in results.csv report.csv; do
    cmp "$tmp/local/$f" "$tmp/mpi/$f" || fail "$f differs from the local run"
  done
  ;;
*) fail "unknown mode $mode" ;;
esac
echo "OK: $mode"

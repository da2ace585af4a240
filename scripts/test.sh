#!/usr/bin/env bash
# Installs what is missing, builds, and runs the whole test suite with ctest:
#  1. Release build: every test (unit, e2e, ...);
#  2. AddressSanitizer + UndefinedBehaviorSanitizer build: the unit tests
#     and the fuzz label (fewer fuzz cases: FORMSIM_FUZZ_CASES, default 25).
#     It builds only those tests and the apps they run (target
#     formsim_unit_fuzz_tests), at -O1 -g1, ASan's recommended level: 2.2x
#     less compile time than -O2 -g (docs/benchmarks.md, "CI time").
# Exits non-zero if anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-2}
bash scripts/install-deps.sh

echo "== Release build and full test suite"
bash scripts/build.sh
(cd build && ctest --output-on-failure -j"$JOBS" --timeout 900)

echo "== ASan + UBSan build: unit and fuzz tests"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
  -DFORMSIM_SANITIZE=ON -DFORMSIM_BUILD_BENCHMARKS=OFF
cmake --build build-asan -j"$JOBS" --target formsim_unit_fuzz_tests
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/lsan.supp:print_suppressions=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export FORMSIM_FUZZ_CASES=${FORMSIM_FUZZ_CASES_ASAN:-25}
(cd build-asan && ctest --output-on-failure -j"$JOBS" -L 'unit|fuzz' --timeout 900)

#!/usr/bin/env bash
# The physics-step convergence study (docs/benchmarks.md, "Physics step"):
#  1. every shipped scenario (config/*.ini but reference.ini) at physics
#     steps 0.25, 0.5, 1, 2, 2.5, 5 and 10 ms (those that divide its control
#     period), each compared with its own 0.25 ms run: largest position and
#     heading deviation of any robot at any tick, settle times, collisions,
#     deepest contact (tests/convergence.cpp);
#  2. the closed-form tests of tests/test_physics.cpp (straight line, spin,
#     arc, top speed, wall stop, push, wheel slip, both Burger models) at
#     every one of those steps: how many pass, and which fail (the
#     both-models comparison, LeanAndHingedAgree/N, on a line of its own;
#     "lean" rolls freely in closed form, "leanOde" is stepped by ODE
#     throughout).
# Usage: scripts/convergence.sh [--build DIR] [--set SECTION.KEY=VALUE]...
#   --set goes to every scenario (e.g. --set scenario.duration_s=60 for a
#   quick look; without it each runs its full duration, several minutes in
#   all). Prints markdown tables; exits non-zero if a run fails.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=build
SETS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --build) BUILD=$2; shift 2 ;;
    --set) SETS+=(--set "$2"); shift 2 ;;
    *) echo "usage: $0 [--build DIR] [--set SECTION.KEY=VALUE]..." >&2; exit 2 ;;
  esac
done
CONFIGS=()
for f in config/*.ini; do
  [ "$(basename "$f")" = reference.ini ] || CONFIGS+=("$f")
done

echo "## Scenarios"
echo
"$BUILD/tests/convergence" "${SETS[@]}" "${CONFIGS[@]}"
echo
echo "## Closed-form tests (tests/test_physics.cpp) at every step"
echo
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
table() {
  jq -r '
    [.testsuites[].testsuite[]
     | select(.result != "SKIPPED" and (.name | test("_[0-9]+us$")))
     | {name: (.name | split("/")[0]), param: (.name | split("/")[1]),
        fail: ((.failures // []) | length > 0)}]
    | group_by(.param)
    | map({model: (.[0].param | split("_")[0]),
           ms: ((.[0].param | split("_")[1] | rtrimstr("us") | tonumber) / 1000),
           n: length, fails: [.[] | select(.fail) | .name]})
    | sort_by(.model, .ms)
    | (["| model | step [ms] | closed-form tests passed | failing |",
        "|---|---:|---:|---|"]
       + map("| \(.model) | \(.ms) | \(.n - (.fails | length)) / \(.n) | \(.fails | join(", ")) |"))
    | .[]' "$1"
}
# Failures are the point here (steps beyond the default): not an error.
FORMSIM_ALL_STEPS=1 "$BUILD/tests/test_physics_steps" \
  --gtest_output="json:$tmp/steps.json" >/dev/null 2>&1 || true
table "$tmp/steps.json"
echo
jq -r '[.testsuites[].testsuite[] | select(.name | startswith("LeanAndHingedAgree/"))]
  | "Both models on one wavy path within 1 cm (LeanAndHingedAgree): \([.[] | select((.failures // []) | length == 0)] | length) of \(length) steps."' \
  "$tmp/steps.json"
echo
echo "The hinged model at the step given, not split by [ode] hinged_max_step_s:"
echo
FORMSIM_NO_SUBSTEP=1 FORMSIM_ALL_STEPS=1 "$BUILD/tests/test_physics_steps" \
  --gtest_output="json:$tmp/raw.json" >/dev/null 2>&1 || true
table "$tmp/raw.json" | grep -v -e '| lean |' -e '| leanOde |'

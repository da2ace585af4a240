#!/usr/bin/env bash
# One command for a newcomer: install what is missing, build, and run the
# default scenario (the thesis's rounded-trajectory Lyapunov case).
# Usage: scripts/quickstart.sh [CONFIG.ini] [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
CONFIG=${1:-config/seed_rounded_lyapunov.ini}
OUT=${2:-out/default}
bash scripts/install-deps.sh
bash scripts/build.sh
./build/apps/formsim/formsim "$CONFIG" --out "$OUT"
echo
echo "Done. Open $OUT/trajectories.png, $OUT/tracking_errors.png,"
echo "$OUT/linear_velocity.png, $OUT/angular_velocity.png;"
echo "numbers in $OUT/summary.json and $OUT/metrics.csv."

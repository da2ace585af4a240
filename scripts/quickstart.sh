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
echo "Done. Open $OUT/overview.png, $OUT/formation.gif and the thesis's"
echo "plots $OUT/trajectories.png, $OUT/tracking_errors.png,"
echo "$OUT/linear_velocity.png, $OUT/angular_velocity.png; numbers in"
echo "$OUT/summary.json and $OUT/metrics.csv; MRPT files: $OUT/run.rawlog"
echo "(rawlog-edit, RawLogViewer), $OUT/run.simplemap, $OUT/map.*, $OUT/run.3Dscene."

#!/usr/bin/env bash
# Configures and builds formsim (Release) into ./build with 2 jobs.
# Usage: scripts/build.sh [extra cmake args...]
set -euo pipefail
cd "$(dirname "$0")/.."
GEN=()
# A new build dir uses Ninja; an existing one keeps its generator.
if [ ! -f build/CMakeCache.txt ] && command -v ninja >/dev/null 2>&1; then
  GEN=(-G Ninja)
fi
cmake -S . -B build "${GEN[@]}" -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build build -j"${JOBS:-2}"

#!/usr/bin/env bash
# Configures and builds trms in Release into build/ (every executable in build/bin).
# Usage: bash scripts/build.sh [extra cmake args]
#   TRMS_TARGET=trms bash scripts/build.sh   builds only that target (the main job
#   needs only the CLI: the tests and benchmarks are half of the build)
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${TRMS_BUILD_DIR:-build}
JOBS=${TRMS_JOBS:-$(nproc)}
source scripts/generator.sh
# shellcheck disable=SC2046  # the generator option is one word or none
cmake -S . -B "$BUILD_DIR" $(trms_generator "$BUILD_DIR") -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
if [ -n "${TRMS_TARGET:-}" ]; then
  cmake --build "$BUILD_DIR" -j "$JOBS" --target "$TRMS_TARGET"
else
  cmake --build "$BUILD_DIR" -j "$JOBS"
fi

#!/usr/bin/env bash
# Builds the whole project and its tests with clang, AddressSanitizer and
# UndefinedBehaviorSanitizer (plus libFuzzer coverage instrumentation, so the
# fuzz targets come from the same build) into build-san/, and runs the suite.
# Usage: bash scripts/sanitize.sh
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD=${TRMS_SAN_BUILD_DIR:-build-san}
source scripts/generator.sh
# shellcheck disable=SC2046  # the generator option is one word or none
CXX=clang++ cmake -S . -B "$BUILD" $(trms_generator "$BUILD") -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTRMS_FUZZ=ON \
  -DTRMS_BUILD_TESTS=ON -DTRMS_BUILD_BENCHMARKS=OFF -DTRMS_PYTHON=OFF -DTRMS_PCH=OFF >/dev/null
cmake --build "$BUILD" -j "${TRMS_JOBS:-$(nproc)}"
cd "$BUILD"
# detect_leaks: the suite runs the CLI as child processes too; leaks fail the run.
# tests/sanitizer/lsan.supp: third-party (libhdf5, libmatio) leaks only.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
LSAN_OPTIONS=suppressions="$ROOT/tests/sanitizer/lsan.supp" UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --output-on-failure -j "${TRMS_JOBS:-$(nproc)}" --timeout 900

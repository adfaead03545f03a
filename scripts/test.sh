#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds (Release), runs every
# test (CTest); then the same suite under ASan + UBSan (clang,
# scripts/sanitize.sh) and every fuzz target for a bounded time
# (scripts/fuzz.sh, TRMS_FUZZ_SECONDS each, default 30).
# Usage: bash scripts/test.sh          (TRMS_TEST_FAST=1: stage 1 only)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
echo "== stage 1/3: Release build and test suite"
bash scripts/build.sh
(cd "${TRMS_BUILD_DIR:-build}" && ctest --output-on-failure -j "${TRMS_JOBS:-$(nproc)}" --timeout 600)
if [ "${TRMS_TEST_FAST:-0}" = "1" ]; then exit 0; fi
echo "== stage 2/3: test suite under AddressSanitizer + UndefinedBehaviorSanitizer"
bash scripts/sanitize.sh
echo "== stage 3/3: fuzz every reader for ${TRMS_FUZZ_SECONDS:-30} s"
bash scripts/fuzz.sh "${TRMS_FUZZ_SECONDS:-30}"
echo "== all stages passed"

#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) into build-san/ (the
# sanitizer build of scripts/sanitize.sh) and runs each for a bounded time on
# its seed corpus. Exit non-zero on a finding.
# Usage: bash scripts/fuzz.sh [SECONDS_PER_TARGET]   (default 30)
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER=${1:-30}
BUILD=${TRMS_SAN_BUILD_DIR:-build-san}
source scripts/generator.sh
# shellcheck disable=SC2046  # the generator option is one word or none
CXX=clang++ cmake -S . -B "$BUILD" $(trms_generator "$BUILD") -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTRMS_FUZZ=ON \
  -DTRMS_BUILD_TESTS=ON -DTRMS_BUILD_BENCHMARKS=OFF -DTRMS_PYTHON=OFF >/dev/null
targets=$(cd tests/fuzz && ls fuzz_*.cc | sed 's/\.cc$//')
cmake --build "$BUILD" -j "${TRMS_JOBS:-$(nproc)}" --target $targets
status=0
for t in $targets; do
  corpus_seed="tests/fuzz/corpus/${t#fuzz_}"
  work=$(mktemp -d)
  [ -d "$corpus_seed" ] && cp -r "$corpus_seed"/. "$work"/
  echo "== $t: ${SECONDS_PER}s"
  if ! "$BUILD/bin/$t" -max_total_time="$SECONDS_PER" -timeout=10 -rss_limit_mb=2048 \
       -artifact_prefix="$BUILD/$t-" -print_final_stats=1 "$work" 2> "$BUILD/$t.log"; then
    echo "FINDING in $t (see $BUILD/$t.log and $BUILD/$t-*)"; tail -30 "$BUILD/$t.log"; status=1
  fi
  grep -E "stat::number_of_executed_units|stat::new_units_added" "$BUILD/$t.log" | sed "s/^/   /"
  rm -rf "$work"
done
exit $status

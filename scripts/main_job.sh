#!/usr/bin/env bash
# The main job on the data the project ships: installs what is missing, builds,
# then runs the whole mission with `trms pipeline`: identify the model from the
# shipped logs, tune the adaptive RH-LQR on the identified model, validate its
# tracking on every shipped scenario (fig4, fig5 and the harder ones) against
# the hover-LQR baseline, also over the fit's uncertainty (Monte-Carlo).
# Results land in results/ (summary.md links every report and plot).
# Usage: bash scripts/main_job.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-results}
bash scripts/setup.sh
TRMS_TARGET=trms bash scripts/build.sh
start=$(date +%s)
set +e
build/bin/trms pipeline --logs data/logs --params data/params/table1.yaml \
  --controller data/controllers/default.yaml --estimator data/controllers/encoders.yaml \
  --scenarios data/scenarios --out "$OUT"
rc=$?
set -e
echo "== main job: pipeline exit code $rc, $(( $(date +%s) - start )) s; open $OUT/summary.md"
echo "   (validation report: $OUT/validate/report.md, plots: $OUT/validate/*.png)"
exit $rc

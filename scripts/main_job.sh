#!/usr/bin/env bash
# The main job on the data the project ships: installs what is missing, builds,
# then runs the toolkit end to end. Results land in results/ (see README).
# Usage: bash scripts/main_job.sh [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-results}
bash scripts/setup.sh
bash scripts/build.sh
mkdir -p "$OUT"
echo "== trms simulate: 60 s multisine identification experiment on the Table I model"
build/bin/trms simulate --params data/params/table1.yaml --excitation multisine --duration 60 \
  --seed 1 --noise 0.001 --out "$OUT/simulate_multisine.csv"
echo "== trms identify: fit the 24 default-free constants to the shipped example logs (made from"
echo "   data/params/true_example.yaml), starting from Table I; held-out chirp for validation"
build/bin/trms identify --params data/params/table1.yaml \
  --log data/logs/train_multisine.csv --log data/logs/train_prbs.csv \
  --validate data/logs/validate_chirp.csv --threads 2 --quiet \
  --out "$OUT/identify_fit.yaml" --report "$OUT/identify_report.json" --plots "$OUT/identify_plots"
echo "== trms identify: the same experiments measured as angles only; --auto-fix holds what they"
echo "   cannot determine"
build/bin/trms identify --params data/params/table1.yaml \
  --log data/logs/angles_multisine.csv --log data/logs/angles_prbs.csv \
  --validate data/logs/validate_chirp.csv --threads 2 --quiet --auto-fix \
  --out "$OUT/identify_angles_fit.yaml" --report "$OUT/identify_angles_report.json"
echo "== done: results in $OUT/"

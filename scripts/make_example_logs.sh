#!/usr/bin/env bash
# Regenerates the synthetic example logs in data/logs (data/README.md) from the
# "true" parameter set data/params/true_example.yaml with `trms simulate`.
# The output is deterministic (fixed seeds, CVODE at its default tolerances).
#
#   scripts/make_example_logs.sh [path/to/trms]    (default: build/bin/trms)
set -euo pipefail
cd "$(dirname "$0")/.."
TRMS=${1:-build/bin/trms}
TRUTH=data/params/true_example.yaml
OUT=data/logs
mkdir -p "$OUT"
# 60 s at 100 Hz around the hover of the true parameters, default amplitudes
# (main +-0.005 N m, tail +-0.003 N m), noise level 0.001: 1 mrad on the
# angles, 0.01 rad/s on their rates, 0.1 rad/s on the rotor speeds.
sim() {
  "$TRMS" simulate --params "$TRUTH" --duration 60 --dt 0.01 --noise 0.001 --no-plot "$@"
}
sim --excitation multisine --seed 1 --out "$OUT/train_multisine.csv"
sim --excitation prbs --seed 2 --out "$OUT/train_prbs.csv"
sim --excitation chirp --seed 3 --out "$OUT/validate_chirp.csv"
# The same two training experiments as a rig that measures only the angles.
sim --excitation multisine --seed 1 --columns alpha_v,alpha_h --out "$OUT/angles_multisine.csv"
sim --excitation prbs --seed 2 --columns alpha_v,alpha_h --out "$OUT/angles_prbs.csv"

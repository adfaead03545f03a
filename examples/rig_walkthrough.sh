#!/bin/bash
# README "Fitting your rig's logs", end to end, on a stand-in for your rig:
# volts-in logs of an open-loop-unstable TRMS recorded in closed loop, angles
# from 2048-count encoders with an arbitrary zero per run, and nobody's good
# start (every free constant x100 or /100 off) -> trms identify --init auto
# (fit with standard errors, k-step validation, residual tests) -> trms tune
# of the voltage controller on the fitted model -> trms validate on the rig.
#
#   bash examples/rig_walkthrough.sh [OUT]     (default results/rig; ~1 min)
#
# On a real rig: replace step 1 by your logs (columns t,u_m,u_t,alpha_v,
# alpha_h[,dalpha_v,dalpha_h],omega_m,omega_t; play the *_inputs.csv files
# that `trms simulate --closed-loop` writes) and far.yaml by your best guess.
set -euo pipefail
cd "$(dirname "$0")/.."
T=${TRMS:-build/bin/trms}
OUT=${1:-results/rig}
mkdir -p "$OUT"

# 0. The stand-in rig and the stabilising LQR used to record it.
{ grep -v '^#' data/params/unstable_example.yaml; echo "input: voltage"; echo "kum: 0.018"
  echo "kut: 0.0036"; } > "$OUT/rig_truth.yaml"
sed -e 's/^R: .*/R:           [0.0324, 0.001296]/' \
    -e 's/^u_min: .*/u_min:       [-1.6667, -2.7778]/' \
    -e 's/^u_max: .*/u_max:       [1.6667, 2.7778]/' \
    data/controllers/unstable_lqr.yaml > "$OUT/lqr_volts.yaml"
# Nobody's good start: every free constant x100 or /100 (alternating).
awk -v list="a1 a2 a3 a4 a5 a6 a7 b1 kfv kfh ktv ktm kth ktt Bv Bh Fv Fh Bmr Btr Cc ah0 kg kum kut" '
  BEGIN { n = split(list, k, " "); for (i = 1; i <= n; ++i) f[k[i]] = (i % 2 == 1) ? 100 : 0.01
          f["a1"] = f["a4"] = f["a5"] = 100; f["a2"] = f["a3"] = f["a6"] = f["a7"] = f["ah0"] = 0.01 }
  { key = $1; sub(":", "", key)
    if (key in f) { printf "%s %.10g\n", $1, $2 * f[key] } else print }' \
  "$OUT/rig_truth.yaml" > "$OUT/far.yaml"

# 1. Three 40 s closed-loop experiments (two to fit, one held out), then the
#    encoders: a zero per run and 2048 counts a turn.
run() {  # name excitation seed zero_v zero_h
  "$T" simulate --params "$OUT/rig_truth.yaml" --excitation "$2" --duration 40 --seed "$3" \
    --noise 0.001 --amplitude-m 0.5 --amplitude-t 2.5 --f-max 0.5 \
    --closed-loop "$OUT/lqr_volts.yaml" --hover 0.6,0 --out "$OUT/raw_$1.csv" --no-plot
  awk -F, -v ov="$4" -v oh="$5" -v q=0.0030679615757712823 'BEGIN { OFS = "," }
    NR == 1 { print; next }
    { for (c = 4; c <= 5; ++c) { v = $c + (c == 4 ? ov : oh)
        $c = sprintf("%.10g", q * int(v / q + (v >= 0 ? 0.5 : -0.5))) } print }' \
    "$OUT/raw_$1.csv" > "$OUT/$1.csv"
}
run A prbs 1 0.037 -0.021
run B multisine 2 -0.052 0.013
run V prbs 3 0.011 0.044

# 2. Identification from the logs alone.
"$T" identify --params "$OUT/far.yaml" --init auto --log "$OUT/A.csv" --log "$OUT/B.csv" \
  --validate "$OUT/V.csv" --quantization alpha_v=0.00307,alpha_h=0.00307 \
  --fit-offsets alpha_v,alpha_h --threads 2 --quiet \
  --out "$OUT/fit.yaml" --report "$OUT/fit.json" --plots "$OUT/fit_plots"

# 3. The voltage controller tuned on the fitted model, robustly (every candidate also
#    scored on two plants with the constants +-15 % off: tuned on the nominal fit alone,
#    --nominal, the controller diverged on the rig in fig4), 4. validated on the rig.
"$T" tune --model "$OUT/fit.yaml" --controller data/controllers/voltage.yaml \
  --scenario data/scenarios/fig4.yaml --scenario data/scenarios/fig5.yaml \
  --budget 300 --seed 1 --quiet --out "$OUT/tuned.yaml" --report "$OUT/tune.json"
"$T" validate --model "$OUT/fit.yaml" --plant "$OUT/rig_truth.yaml" --controller "$OUT/tuned.yaml" \
  --scenario data/scenarios/fig4.yaml --scenario data/scenarios/fig5.yaml \
  --out "$OUT/validate"

# fig4 on a plant 15 % away from the controller's model: every identified constant moved by 15 %
# in the direction that makes the loop harder for a controller designed on the model (inertias
# and the cos gravity moment b1 +15 %, the restoring sin moment b2 -15 %, thrust coefficients
# -15 % (less control authority), drags and frictions +15 % (Bh -15 %: less yaw damping), cable
# spring and gyroscopic coefficient +15 %). The controller keeps linearising its model.
# Starts from x0 = 0: level beam, rotors stopped.
name: mismatch15
duration: 60           # [s]
x0: [0, 0, 0, 0, 0, 0]
reference:             # w(t) [rad]
  alpha_v:
    - {type: sine, amplitude: 0.2, period: 20}
  alpha_h:
    - {type: sine, amplitude: 0.5, period: 30}
disturbance:           # d(t) [N m] on the pitch and yaw equations
  d_v:
    - {type: sine, amplitude: 0.004, period: 7}
  d_h:
    - {type: sine, amplitude: 0.002, period: 11, phase: 1}
transient: 10          # [s]
plant_scale: {a1: 1.15, a2: 1.15, a3: 1.15, a4: 1.15, a5: 1.15, a6: 1.15, a7: 1.15, b1: 1.15,
              b2: 0.85, kfv: 0.85, kfh: 0.85, ktv: 1.15, ktm: 1.15, kth: 1.15, ktt: 1.15,
              Bv: 1.15, Bh: 0.85, Fv: 1.15, Fh: 1.15, Bmr: 1.15, Btr: 1.15, Cc: 1.15, kg: 1.15}
thresholds:           # trms validate's verdict: requirements, not measured figures with a margin.
                      # RMSE: at least twice better than the hover-LQR baseline on the Table I model
                      # (0.0327 / 0.0417 rad, docs/validate.md).
  rmse_after_transient: {alpha_v: 0.016, alpha_h: 0.02}      # [rad]
  max_abs_error_after_transient: {alpha_v: 0.09, alpha_h: 0.17}   # [rad]

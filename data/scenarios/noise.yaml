# fig4 with measurement noise on the state the controller sees: sigma 1 mrad on the angles,
# 0.01 rad/s on the rates, 0.1 rad/s on the rotor speeds (as trms simulate --noise 0.001).
# Starts from x0 = 0: level beam, rotors stopped.
name: noise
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
noise: {sigma: 0.001, seed: 7}
thresholds:           # trms validate's verdict: requirements, not measured figures with a margin.
                      # RMSE: at least twice better than the hover-LQR baseline on the Table I model
                      # (0.0248 / 0.0362 rad, docs/validate.md).
  rmse_after_transient: {alpha_v: 0.012, alpha_h: 0.018}      # [rad]
  max_abs_error_after_transient: {alpha_v: 0.07, alpha_h: 0.15}   # [rad]

# fig4 as a rig measures it: only the two encoder angles, 2048 counts per
# revolution (a step of 2 pi/2048 = 3.07 mrad), sampled at the controller's
# 100 Hz (delta = 0.01 s). Needs a controller with a state estimator
# (data/controllers/encoders.yaml); a full-state controller ignores
# `measurement` and sees the true state. Starts from x0 = 0: level beam,
# rotors stopped.
name: encoders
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
measurement:
  channels: [alpha_v, alpha_h]
  quantization: {counts_per_rev: 2048}
thresholds:           # the same requirements as fig4 (<= 4 / 8 mrad RMSE)
  rmse_after_transient: {alpha_v: 0.004, alpha_h: 0.008}      # [rad]
  max_abs_error_after_transient: {alpha_v: 0.07, alpha_h: 0.15}   # [rad]

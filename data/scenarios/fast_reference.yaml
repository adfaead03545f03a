# A faster reference than the paper's: pitch period 8 s (paper 20 s), yaw 12 s (paper 30 s), same
# amplitudes and fig4's disturbances; starts at hover so the metrics see tracking, not spin-up.
name: fast_reference
duration: 40           # [s]
x0: hover
reference:             # w(t) [rad]
  alpha_v:
    - {type: sine, amplitude: 0.2, period: 8}
  alpha_h:
    - {type: sine, amplitude: 0.5, period: 12}
disturbance:           # d(t) [N m]
  d_v:
    - {type: sine, amplitude: 0.004, period: 7}
  d_h:
    - {type: sine, amplitude: 0.002, period: 11, phase: 1}
transient: 5           # [s]
thresholds:           # trms validate's verdict: requirements, not measured figures with a margin.
                      # RMSE: never worse than the hover-LQR baseline on the Table I model
                      # (0.0555 / 0.0724 rad, docs/validate.md).
  rmse_after_transient: {alpha_v: 0.05, alpha_h: 0.07}      # [rad]
  max_abs_error_after_transient: {alpha_v: 0.12, alpha_h: 0.35}   # [rad]

# The paper's Fig. 4: sinus references and time-dependent disturbances
# (numbers of docs/model.md, section "The paper's simulations").
# Starts from x0 = 0: level beam, rotors stopped.
name: fig4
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
thresholds:           # trms validate's verdict: requirements, not measured figures with a margin.
                      # RMSE: the tracking goal on the paper's scenarios (<= 4 / 8 mrad).
  rmse_after_transient: {alpha_v: 0.004, alpha_h: 0.008}      # [rad]
  max_abs_error_after_transient: {alpha_v: 0.07, alpha_h: 0.15}   # [rad]

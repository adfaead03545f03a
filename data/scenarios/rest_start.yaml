# Start from rest: the beam hanging on gravity (pitch ~ -0.19 rad on Table I), rotors stopped,
# then a pitch step up through the level and a yaw step: the controller has to spin the rotors up
# from zero (singular F at the first samples) and lift the beam over a large angle.
name: rest_start
duration: 40           # [s]
x0: rest
reference:             # w(t) [rad]
  alpha_v:
    - {type: step, amplitude: 0.3, time: 20}
  alpha_h:
    - {type: step, amplitude: 0.4, time: 25}
disturbance:           # d(t) [N m]
  d_v:
    - {type: constant, value: 0}
  d_h:
    - {type: constant, value: 0}
transient: 10          # [s]
thresholds:           # trms validate's verdict: requirements, not measured figures with a margin.
                      # RMSE: never worse than the hover-LQR baseline on the Table I model
                      # (0.0633 / 0.0808 rad, docs/validate.md). The goal of 0.02 / 0.04 rad
                      # is out of reach within the input bounds: examples/step_rmse_bound.py
                      # bounds any controller at >= 0.0352 / 0.0519 rad on Table I (the
                      # shipped controller: 0.0371 / 0.0745).
  rmse_after_transient: {alpha_v: 0.06, alpha_h: 0.08}      # [rad]

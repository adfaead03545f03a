# fig4 on a plant 15 % away from the controller's model (../params/mismatch15.yaml): the
# controller keeps linearising Table I while the plant has other constants.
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
plant: ../params/mismatch15.yaml

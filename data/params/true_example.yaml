# "True" parameters of the synthetic example logs in data/logs (data/README.md):
# every fitted constant is 20-30 % away from Table I (data/params/table1.yaml),
# the measured lengths lm, lt, H, r_mr and the model setting eps_f are Table I's.
# Ratios to Table I: a1 1.25, a2 0.77, a3 1.20, a4 0.80, a5 1.26, a6 1.20,
# a7 0.80, b1 1.22, b2 0.80, kfv 1.20, kfh 0.78, ktv 1.25, ktm 0.80, kth 1.25,
# ktt 0.75, Bv 1.30, Bh 0.75, Fv 1.25, Fh 0.80, Bmr 1.20, Btr 0.80, Cc 1.25,
# kg 0.80; ah0 is 0.11 rad (24 %) from Table I's.
# TRMS parameters (keys and units of docs/model.md).
a1:    0.0434                  # [kg m^2] lumped inertia (pitch)
a2:    0.001                   # [kg m^2] lumped inertia (pitch-yaw coupling, sin)
a3:    0.0003                  # [kg m^2] lumped inertia (pitch-yaw coupling, cos)
a4:    0.0232                  # [kg m^2] lumped inertia (yaw, cos^2 part)
a5:    0.0059                  # [kg m^2] lumped inertia (yaw, constant part)
a6:    1.49e-05                # [kg m^2] tail rotor inertia
a7:    5.1e-05                 # [kg m^2] main rotor inertia
b1:    0.0498                  # [N m] lumped gravity moment (cos alpha_v)
b2:    0.1723                  # [N m] lumped gravity moment (sin alpha_v)
kfv:   1.356e-05               # [N s^2] main rotor thrust coefficient
kfh:   1.74e-06                # [N s^2] tail rotor thrust coefficient
ktv:   4.56e-07                # [N m s^2] main rotor drag (rotor equation)
ktm:   2.92e-07                # [N m s^2] main rotor drag reaction on yaw
kth:   3.05e-08                # [N m s^2] tail rotor drag (rotor equation)
ktt:   1.83e-08                # [N m s^2] tail rotor drag reaction on pitch
Bv:    0.0078                  # [N m s] pivot viscous friction, vertical
Bh:    0.075                   # [N m s] pivot viscous friction, horizontal
Fv:    0.00125                 # [N m] pivot Coulomb friction, vertical
Fh:    0.008                   # [N m] pivot Coulomb friction, horizontal
Bmr:   5.4e-05                 # [N m s] main motor viscous friction
Btr:   1.84e-05                # [N m s] tail motor viscous friction
Cc:    0.02                    # [N m/rad] cable spring constant
ah0:   -0.35                   # [rad] cable rest yaw angle
kg:    0.04                    # [s] gyroscopic coefficient
lm:    0.254                   # [m] main part of the beam (measured)
lt:    0.282                   # [m] tail part of the beam (measured)
H:     0.5                     # [m] pivot height above the base
r_mr:  0.155                   # [m] main rotor radius in the ground effect
eps_f: 0.01                    # [rad/s] friction smoothing (model setting)

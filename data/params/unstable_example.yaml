# An open-loop-unstable rig for the closed-loop experiment design
# (`trms simulate --excitation TYPE --closed-loop CTRL.yaml`, data/README.md):
# data/params/true_example.yaml with a gravity moment b1 = 0.08, b2 = 0.02 N m,
# so that the hover at a pitch of 0.6 rad is open-loop unstable
# (b1 sin > b2 cos there; an eigenvalue of +0.20 1/s, docs/identify.md).
# The same rig as the tests' UnstableRig() (tests/identify/closed_loop_log.h).
# TRMS parameters (keys and units of docs/model.md).
a1:    0.0434                  # [kg m^2] lumped inertia (pitch)
a2:    0.001                   # [kg m^2] lumped inertia (pitch-yaw coupling, sin)
a3:    0.0003                  # [kg m^2] lumped inertia (pitch-yaw coupling, cos)
a4:    0.0232                  # [kg m^2] lumped inertia (yaw, cos^2 part)
a5:    0.0059                  # [kg m^2] lumped inertia (yaw, constant part)
a6:    1.49e-05                # [kg m^2] tail rotor inertia
a7:    5.1e-05                 # [kg m^2] main rotor inertia
b1:    0.08                    # [N m] lumped gravity moment (cos alpha_v)
b2:    0.02                    # [N m] lumped gravity moment (sin alpha_v)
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

# An example voltage-input TRMS: docs/model.md's values (data/params/table1.yaml) driven
# through the actuator of docs/model.md: torque = kum u_m, kut u_t with the inputs in volts.
# kum = 0.03 N m / 2 V and kut = 0.01 N m / 2.5 V map data/controllers/voltage.yaml's box
# (|u_m| <= 2 V, |u_t| <= 2.5 V) onto the default controller's torque box (0.03, 0.01 N m):
# hover (alpha = 0) at u_m = 0.7063 V, u_t = 0.9350 V (tau_m 1.0594e-2, tau_t 3.7398e-3 N m).
input: voltage          # inputs u_m, u_t [V]; torques kum u_m, kut u_t
a1:    0.0347                  # [kg m^2] lumped inertia (pitch)
a2:    0.0013                  # [kg m^2] lumped inertia (pitch-yaw coupling, sin)
a3:    0.0002497               # [kg m^2] lumped inertia (pitch-yaw coupling, cos)
a4:    0.029                   # [kg m^2] lumped inertia (yaw, cos^2 part)
a5:    0.0047                  # [kg m^2] lumped inertia (yaw, constant part)
a6:    1.24e-05                # [kg m^2] tail rotor inertia
a7:    6.36e-05                # [kg m^2] main rotor inertia
b1:    0.0408                  # [N m] lumped gravity moment (cos alpha_v)
b2:    0.2154                  # [N m] lumped gravity moment (sin alpha_v)
kfv:   1.13e-05                # [N s^2] main rotor thrust coefficient
kfh:   2.23e-06                # [N s^2] tail rotor thrust coefficient
ktv:   3.646e-07               # [N m s^2] main rotor drag (rotor equation)
ktm:   3.646e-07               # [N m s^2] main rotor drag reaction on yaw
kth:   2.436e-08               # [N m s^2] tail rotor drag (rotor equation)
ktt:   2.436e-08               # [N m s^2] tail rotor drag reaction on pitch
Bv:    0.006                   # [N m s] pivot viscous friction, vertical
Bh:    0.1                     # [N m s] pivot viscous friction, horizontal
Fv:    0.001                   # [N m] pivot Coulomb friction, vertical
Fh:    0.01                    # [N m] pivot Coulomb friction, horizontal
Bmr:   4.5e-05                 # [N m s] main motor viscous friction
Btr:   2.3e-05                 # [N m s] tail motor viscous friction
Cc:    0.016                   # [N m/rad] cable spring constant
ah0:   -0.4602                 # [rad] cable rest yaw angle
kg:    0.05                    # [s] gyroscopic coefficient
lm:    0.254                   # [m] main part of the beam (measured)
lt:    0.282                   # [m] tail part of the beam (measured)
H:     0.5                     # [m] pivot height above the base
r_mr:  0.155                   # [m] main rotor radius in the ground effect
eps_f: 0.01                    # [rad/s] friction smoothing (model setting)
kum:   0.015                   # [N m/V] main motor torque per volt (input: voltage)
kut:   0.004                   # [N m/V] tail motor torque per volt (input: voltage)

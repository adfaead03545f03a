# A 15 % plant mismatch for data/scenarios/mismatch15.yaml: Table I (table1.yaml) with every
# identified constant moved by 15 % in the direction that makes the loop harder for a controller
# designed on Table I: inertias and the cos gravity moment b1 +15 %, the restoring sin moment b2
# -15 %, thrust coefficients -15 % (less control authority), drags and frictions +15 % (Bh -15 %:
# less yaw damping), cable spring and gyroscopic coefficient +15 %; ah0, the measured lengths and
# eps_f as Table I.
a1:    0.039905                # [kg m^2] lumped inertia (pitch)
a2:    0.001495                # [kg m^2] lumped inertia (pitch-yaw coupling, sin)
a3:    0.000287155             # [kg m^2] lumped inertia (pitch-yaw coupling, cos)
a4:    0.03335                 # [kg m^2] lumped inertia (yaw, cos^2 part)
a5:    0.005405                # [kg m^2] lumped inertia (yaw, constant part)
a6:    1.426e-05               # [kg m^2] tail rotor inertia
a7:    7.314e-05               # [kg m^2] main rotor inertia
b1:    0.04692                 # [N m] lumped gravity moment (cos alpha_v)
b2:    0.18309                 # [N m] lumped gravity moment (sin alpha_v)
kfv:   9.605e-06               # [N s^2] main rotor thrust coefficient
kfh:   1.8955e-06              # [N s^2] tail rotor thrust coefficient
ktv:   4.1929e-07              # [N m s^2] main rotor drag (rotor equation)
ktm:   4.1929e-07              # [N m s^2] main rotor drag reaction on yaw
kth:   2.8014e-08              # [N m s^2] tail rotor drag (rotor equation)
ktt:   2.8014e-08              # [N m s^2] tail rotor drag reaction on pitch
Bv:    0.0069                  # [N m s] pivot viscous friction, vertical
Bh:    0.085                   # [N m s] pivot viscous friction, horizontal
Fv:    0.00115                 # [N m] pivot Coulomb friction, vertical
Fh:    0.0115                  # [N m] pivot Coulomb friction, horizontal
Bmr:   5.175e-05               # [N m s] main motor viscous friction
Btr:   2.645e-05               # [N m s] tail motor viscous friction
Cc:    0.0184                  # [N m/rad] cable spring constant
ah0:   -0.4602                 # [rad] cable rest yaw angle
kg:    0.0575                  # [s] gyroscopic coefficient
lm:    0.254                   # [m] main part of the beam (measured)
lt:    0.282                   # [m] tail part of the beam (measured)
H:     0.5                     # [m] pivot height above the base
r_mr:  0.155                   # [m] main rotor radius in the ground effect
eps_f: 0.01                    # [rad/s] friction smoothing (model setting)

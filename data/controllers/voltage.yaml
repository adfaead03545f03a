# The default adaptive RH-LQR (data/controllers/default.yaml) for a voltage-input model
# (`input: voltage`, e.g. data/params/voltage_example.yaml): the inputs u = (u_m, u_t) are
# motor voltages, so the input box U and the input weight R are in volts.
#   U: |u_m| <= 2 V (main), |u_t| <= 2.5 V (tail).
#   R: default.yaml's R0 = diag(10, 10) per (N m)^2 expressed per V^2 with the example's
#      actuator gains (kum = 0.015, kut = 0.004 N m/V): 10 kum^2 = 2.25e-3, 10 kut^2 = 1.6e-4.
#      On voltage_example.yaml this is default.yaml's controller on table1.yaml, input for input.
# Q, mu, gamma, the R bounds, the c^ filter and step 4's trajectory-aware target (with its
# reference prefilter) are default.yaml's (dimensionless, per state or in seconds).
type:        rh_lqr
delta:       0.01
Q:           [30, 30, 3, 3, 1e-8, 1e-8]
R:           [2.25e-3, 1.6e-4]
mu:          0.9
gamma:       2
R_min:       1
R_max:       10
max_rescale: 10
u_min:       [-2, -2.5]    # [V]
u_max:       [2, 2.5]      # [V]
rcond_min:   1e-9
c_hat_filter: 0.1      # [s]
reference_mode: trajectory
reference_filter: 0.2  # [s]

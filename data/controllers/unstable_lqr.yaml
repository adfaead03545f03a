# A hover-LQR for the open-loop-unstable rig data/params/unstable_example.yaml at a
# pitch of 0.6 rad, to run an identification experiment in closed loop:
#   trms simulate --params data/params/unstable_example.yaml --excitation prbs \
#     --closed-loop data/controllers/unstable_lqr.yaml --hover 0.6,0 --out run.csv
# The weights of the tests' closed-loop logs (tests/identify/closed_loop_log.h):
# Q = diag(1, 0.01, 0.1, 0.001, 1e-6, 1e-6), R = 100 I, and docs/model.md's input
# box U (|tau_m| <= 0.03 N m, |tau_t| <= 0.01 N m). `trms simulate --closed-loop`
# uses delta, Q, R, u_min and u_max; the other keys are the schema's
# (controller_config.h) and unused there.
type:        lqr_hover
delta:       0.01
Q:           [1, 0.01, 0.1, 0.001, 1e-6, 1e-6]
R:           [100, 100]
mu:          0.9
gamma:       2
R_min:       1
R_max:       1
max_rescale: 10
u_min:       [-0.03, -0.01]   # [N m]
u_max:       [0.03, 0.01]     # [N m]
rcond_min:   1e-9

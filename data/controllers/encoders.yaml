# The default adaptive RH-LQR (data/controllers/default.yaml, the same
# settings) with an extended Kalman filter for a rig that measures only the two
# encoder angles (data/scenarios/encoders.yaml: 2048 counts/rev, 100 Hz). A
# separate file so default.yaml keeps its full-state figures; the two differ
# only in `estimator` (schema: control/include/trms/controller_config.h,
# control/include/trms/estimator.h).
type:        rh_lqr
delta:       0.01
Q:           [30, 30, 3, 3, 1e-8, 1e-8]
R:           [10, 10]
mu:          0.9
gamma:       2
R_min:       1
R_max:       10
max_rescale: 10
u_min:       [-0.03, -0.01]
u_max:       [0.03, 0.01]
rcond_min:   1e-9
c_hat_filter: 0.1      # [s]
reference_mode: trajectory
reference_filter: 0.2  # [s]
estimator:
  type: ekf
  measured: [alpha_v, alpha_h]
  # Std dev of the process noise per sqrt(s): small on the angles (the model
  # integrates the rates exactly), larger on the rates and rotor speeds (model
  # error), and on the disturbance torques d_v, d_h [N m/sqrt(s)], estimated
  # as random walks (fig4's disturbances are sines of 4 and 2 mN m).
  # Chosen on data/scenarios/encoders.yaml by a 36-point sweep (measurement
  # noise 9e-4..3.6e-3, rate noise 0.001..0.03, d_v 0.001..0.004) with the
  # main job's tuned controller (`trms validate --estimator`; README), RMSE
  # after transient with the EKF / on the full state: tuned 1.63 / 1.40
  # (measurement_noise 1.8e-3: 1.96 / 1.31), this file's own weights 1.17 /
  # 1.20 (1.8e-3: 1.20 / 1.11; without d: 2.56 / 2.65).
  process_noise: {alpha_v: 1e-4, alpha_h: 1e-4, dalpha_v: 0.003, dalpha_h: 0.003,
                  omega_m: 0.3, omega_t: 0.3, d_v: 0.002, d_h: 0.001}
  # The white-noise equivalent of a 2048-count encoder's quantisation,
  # (2 pi/2048)/sqrt(12) = 8.86e-4 rad, rounded up.
  measurement_noise: {alpha_v: 9e-4, alpha_h: 9e-4}
  # The estimate starts from the scenario's x0 (the rig's known start).
  initial_std: {alpha_v: 0.01, alpha_h: 0.01, dalpha_v: 0.1, dalpha_h: 0.1, omega_m: 10,
                omega_t: 10, d_v: 0.005, d_h: 0.005}

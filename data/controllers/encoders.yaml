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
  # Std dev of the process noise per sqrt(s): tiny on the angles (the model
  # integrates the rates exactly), larger on the rates and rotor speeds (model
  # error). The disturbance torques d_v, d_h are integrated random walks
  # (disturbance_model, estimator.h): their rates d_v', d_h' are random walks
  # of disturbance_rate_noise [N m/s/sqrt(s)] and d_v, d_h their integrals
  # (process noise d_v, d_h: 0), a model that follows fig4's disturbance
  # sines (4 and 2 mN m, periods 7 and 11 s) with a rate instead of a lag.
  # Measured on data/scenarios/encoders.yaml (`trms validate`, README "State
  # estimation"), RMSE after transient with the EKF / on the full state,
  # pitch / yaw: the main job's tuned controller (`--estimator`) 1.41 / 1.21,
  # this file's own weights 1.07 / 1.04. The ratio is ragged under the noise
  # settings; this point is not robust. Of its 13 neighbours (each changed
  # setting x2 and /2) 6 stay <= 1.5 on the pitch: d_h' noise 0.00075 / 0.003
  # 1.34 / 1.49, rate noise 0.0015 / 0.006 1.40 / 1.46, measurement noise
  # 5e-5 1.39, d_h 0.001 1.35; 7 do not: d_v' noise 0.0015 / 0.006 1.62 /
  # 1.57, measurement noise 2e-4 1.85, rotor speed 0.5 / 2 1.85 / 1.85, d_h
  # 0.0005 1.57, d_v 0.00025 1.68. Both rate noises scaled together x0.5..x2:
  # 1.34..1.44. The random walk of before
  # (d_v 0.002, d_h 0.001, no rate states) gave 1.55 / 1.24 and 1.09 / 1.06,
  # its neighbours 1.60..1.71 on the pitch.
  process_noise: {alpha_v: 1e-6, alpha_h: 1e-6, dalpha_v: 0.003, dalpha_h: 0.003,
                  omega_m: 1, omega_t: 1, d_v: 0, d_h: 0}
  disturbance_model: integrated_random_walk
  disturbance_rate_noise: {d_v: 0.003, d_h: 0.0015}
  # The encoders' rounding (2048 counts/rev, a step of 2 pi/2048 = 3.07
  # mrad): the quantised update (estimator.h) keeps the prediction where the
  # model puts it inside the reported count's cell. measurement_noise is then
  # only a small extra noise on top of the rounding.
  measurement_noise: {alpha_v: 1e-4, alpha_h: 1e-4}
  quantization: {counts_per_rev: 2048}
  # The estimate starts from the scenario's x0 (the rig's known start).
  initial_std: {alpha_v: 0.01, alpha_h: 0.01, dalpha_v: 0.1, dalpha_h: 0.1, omega_m: 10,
                omega_t: 10, d_v: 0.005, d_h: 0.005}

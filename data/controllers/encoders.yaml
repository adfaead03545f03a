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
  # error), and on the disturbance torques d_v, d_h [N m/sqrt(s)], estimated
  # as random walks (fig4's disturbances are sines of 4 and 2 mN m).
  # Measured on data/scenarios/encoders.yaml (`trms validate`, README "State
  # estimation"), RMSE after transient with the EKF / on the full state,
  # pitch / yaw: the main job's tuned controller (`--estimator`) 1.55 / 1.24,
  # this file's own weights 1.09 / 1.06. Chosen by a 36-point sweep with the
  # quantised update and the tuned controller (measurement noise 1e-5..6e-4,
  # angle noise 1e-6..1e-3, rate noise 3e-4..0.03, rotor speed 0.1..3, d_v
  # 0.0014..0.004): its pitch ratio 1.54..2.64, ragged; none reached 1.5.
  # This point's 1.55 is a lucky one: its six neighbours (measurement noise
  # 5e-5 / 2e-4, rate noise 0.002 / 0.004, rotor speed 0.6 / 1.5) give
  # 1.60..1.71 on the pitch, 1.23..1.33 on the yaw. The earlier setting (no quantization, measurement noise
  # 9e-4, angle noise 1e-4, rotor speed 0.3) gave 1.63 / 1.40 and 1.17 / 1.20.
  process_noise: {alpha_v: 1e-6, alpha_h: 1e-6, dalpha_v: 0.003, dalpha_h: 0.003,
                  omega_m: 1, omega_t: 1, d_v: 0.002, d_h: 0.001}
  # The encoders' rounding (2048 counts/rev, a step of 2 pi/2048 = 3.07
  # mrad): the quantised update (estimator.h) keeps the prediction where the
  # model puts it inside the reported count's cell. measurement_noise is then
  # only a small extra noise on top of the rounding.
  measurement_noise: {alpha_v: 1e-4, alpha_h: 1e-4}
  quantization: {counts_per_rev: 2048}
  # The estimate starts from the scenario's x0 (the rig's known start).
  initial_std: {alpha_v: 0.01, alpha_h: 0.01, dalpha_v: 0.1, dalpha_h: 0.1, omega_m: 10,
                omega_t: 10, d_v: 0.005, d_h: 0.005}

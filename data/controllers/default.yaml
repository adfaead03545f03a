# The default adaptive RH-LQR (schema: control/include/trms/controller_config.h).
# Chosen on fig4/fig5 from x0 = 0 (rotors stopped) with the Table I model, and
# checked for robustness on plants with thrust coefficients +-15 %, inertias
# +15 %, gravity/cable/friction changes (no divergence; see the branch report).
# Q/R ratio: the angles 10x their rates, rotor speeds (nearly) free: a penalty
# on omega - omega_s slows the loop, since x_s moves omega_s far when the
# thrust derivative is small. R = s R0 with s in [R_min, R_max] = [1, 10]:
# R never drops below R0 (the sampled loop at delta = 0.01 s stays stable, max
# |eig| of the discretised hover loop 0.97), step 6 may soften it tenfold.
# No `estimator` key: full-state feedback. data/controllers/encoders.yaml is
# this controller with an extended Kalman filter on the encoder angles.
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
# Extension (controller_config.h, rh_lqr.h): low-pass c^ with a 0.1 s time constant. 0 (or no key)
# is docs/model.md's algorithm exactly; with 1 mrad of angle noise that c^ puts the inputs on their
# bounds most of the time (data/scenarios/noise.yaml: RMSE after transient 0.039/0.054 rad with 0,
# 0.012/0.023 rad with 0.1 s), while fig4/fig5 without noise track the same (within 4 %).
c_hat_filter: 0.1      # [s]
# Step 4's target (controller_config.h, rh_lqr.h): `trajectory` follows the reference with its
# rates and the model's feedforward along it (fig4 RMSE after transient 0.0017/0.0011 rad on the
# Table I model, `paper` 0.0116/0.0243 rad); `paper` is docs/model.md's algorithm (a static
# equilibrium with zero rates). The steps and pulses of a reference pass through a critically
# damped prefilter with this time constant (signal.h) for their derivatives.
reference_mode: trajectory
reference_filter: 0.2  # [s]

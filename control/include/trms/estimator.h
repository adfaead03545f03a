// The controller's state estimator (controller key `estimator`,
// controller_config.h): a discrete extended Kalman filter on the one model
// (model.h), for a rig that measures only some channels (the encoder angles,
// perhaps the rotor speeds) while the RH-LQR needs the full state.
//
// The filter's state is z = (x, d): the 6 model states and the 2 disturbance
// torques d_v, d_h of docs/model.md, modelled as random walks (process noise
// d_v, d_h; 0 keeps d = 0, a 6-state EKF). Every sample t_k = k delta:
//
//   Update(y_k):   y_k = H z_k + v_k, H selects the measured channels, v_k ~
//                  N(0, diag(r^2)) (measurement_noise). The channels are
//                  processed one at a time (sequential scalar updates: exact
//                  for a diagonal R and free of any matrix inverse), Joseph
//                  form for P.
//                  With `quantization` (a step q > 0 for the channel) the
//                  update is that of a quantised measurement instead: the
//                  channel (plus v_k) lies in the cell [y - q/2, y + q/2]
//                  around the reported count; the prediction's normal is
//                  truncated to the cell and z, P take the moments of that
//                  posterior (assumed density filtering). Between count
//                  changes this keeps the model's prediction where it is
//                  inside the cell instead of pulling it to the cell's
//                  centre as white noise of variance q^2/12 would; v_k is
//                  then a small extra noise (model mismatch, jitter). When the
//                  prediction is numerically outside the cell (probability
//                  below 1e-9) the Gaussian update with r^2 + q^2/12 is used.
//   Predict(u_k):  z_{k+1} = Phi(z_k, u_k): the model's continuous dynamics
//                  f(x, u, d) integrated over one sample with the input held,
//                  classical RK4 with ceil(delta / 5 ms) equal steps; the
//                  Jacobian dPhi/dz by forward-mode autodiff (ceres::Jet) of
//                  that same RK4 step through TrmsModel, the linearisation the
//                  controller uses. P := Phi P Phi' + diag(q^2) delta.
//
// With `disturbance_model: integrated_random_walk` the filter has 10 states
// z = (x, d, w): w = d' is a random walk (process noise disturbance_rate_noise)
// and d its integral (plus the process noise d_v, d_h), a model that follows
// a smooth disturbance (fig4's sines) with a rate instead of a lag. The rate
// starts at 0 with zero variance. Default random_walk: w is absent (kept 0,
// out of P), the 8-state filter above.
//
// Hand-written rather than a library: no Debian-packaged Kalman filter works
// on a templated model with autodiff Jacobians and fixed-size storage; RK4 is
// hand-written because the simulator's integrators (CVODE, Dormand-Prince)
// are adaptive and allocate, and Step must not.
//
// Step allocates nothing (fixed-size Eigen, Jets on the stack). When the
// model is not defined along the prediction (or it is not finite), the
// estimate is kept, P grows by the process noise and `failures` counts it.
#pragma once

#include <Eigen/Core>

#include "trms/controller_config.h"
#include "trms/model.h"
#include "trms/parameters.h"

namespace trms {

// The measurement of the measured channels (at most 6), in
// EstimatorConfig::measured's order; fixed capacity, no heap.
using MeasurementVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kNx, 1>;

class Ekf {
 public:
  using AugmentedVector = Eigen::Matrix<double, kNz, 1>;
  using AugmentedMatrix = Eigen::Matrix<double, kNz, kNz>;
  // The filter's own storage: (x, d, w), w = d' (zero and out of P unless
  // the disturbance model is the integrated random walk).
  static constexpr int kNf = kNz + kNd;
  using FilterVector = Eigen::Matrix<double, kNf, 1>;
  using FilterMatrix = Eigen::Matrix<double, kNf, kNf>;

  // TRMS_DEMANDs config.enabled() and valid settings (the loader checks them).
  Ekf(const EstimatorConfig& config, const Parameters& model, double delta);

  // The estimate before the first measurement: x0 (d = 0), P = diag(initial_std^2).
  void Reset(const StateVector& x0);
  // Corrects the prediction with y (size num_measured(), finite).
  void Update(const MeasurementVector& y);
  // Propagates the estimate over one sample with the input u held.
  void Predict(const InputVector& u);

  // The current estimate: after Predict the prediction for the next sample.
  StateVector x_hat() const { return z_.head<kNx>(); }
  // The estimate of the last Update (before the Predict that followed it):
  // the x^ the controller used at that sample.
  const StateVector& x_hat_updated() const { return x_updated_; }
  DisturbanceVector d_hat() const { return z_.segment<kNd>(kNx); }
  // The estimate of the disturbances' rate (0 unless integrated_random_walk).
  DisturbanceVector d_rate_hat() const { return z_.tail<kNd>(); }
  // The covariance of (x, d); P_full() adds w.
  AugmentedMatrix P() const { return P_.topLeftCorner<kNz, kNz>(); }
  const FilterMatrix& P_full() const { return P_; }
  int num_measured() const { return static_cast<int>(config_.measured.size()); }
  long failures() const { return failures_; }
  // The measured channels of a full state x, in the measured order.
  MeasurementVector Select(const StateVector& x) const;

 private:
  void UpdateGaussian(int i, double y, double r2);
  // false when the cell is numerically empty under the prediction.
  bool UpdateQuantized(int i, double y, double r2, double q);
  // Predict with N = kNz (random walk) or kNf (integrated random walk) states.
  template <int N>
  void PredictN(const InputVector& u);

  EstimatorConfig config_;
  Parameters model_;
  double delta_;
  int substeps_;
  FilterMatrix Qd_;
  FilterVector z_ = FilterVector::Zero();
  FilterMatrix P_ = FilterMatrix::Zero();
  StateVector x_updated_ = StateVector::Zero();
  long failures_ = 0;
};

}  // namespace trms

#include "trms/estimator.h"

#include <cmath>
#include <string>

#include <ceres/jet.h>

#include "trms/errors.h"

namespace trms {

namespace {

using Jet = ceres::Jet<double, kNz>;

// dz/dt = (f(x, u, d), 0, 0): the model with d as (random-walk) states.
bool AugmentedRate(const Jet* z, const Jet* u, const ParameterSet<Jet>& p, Jet* dz) {
  const bool ok = TrmsModel()(z, u, z + kNx, p, dz);
  dz[kNx] = Jet(0.0);
  dz[kNx + 1] = Jet(0.0);
  return ok;
}

// One classical RK4 step of length h on z (the Jets carry dz/dz0).
bool Rk4Step(Jet* z, const Jet* u, const ParameterSet<Jet>& p, double h) {
  Jet k1[kNz], k2[kNz], k3[kNz], k4[kNz], tmp[kNz];
  if (!AugmentedRate(z, u, p, k1)) return false;
  for (int i = 0; i < kNz; ++i) tmp[i] = z[i] + (0.5 * h) * k1[i];
  if (!AugmentedRate(tmp, u, p, k2)) return false;
  for (int i = 0; i < kNz; ++i) tmp[i] = z[i] + (0.5 * h) * k2[i];
  if (!AugmentedRate(tmp, u, p, k3)) return false;
  for (int i = 0; i < kNz; ++i) tmp[i] = z[i] + h * k3[i];
  if (!AugmentedRate(tmp, u, p, k4)) return false;
  for (int i = 0; i < kNz; ++i) z[i] += (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  return true;
}

}  // namespace

Ekf::Ekf(const EstimatorConfig& config, const Parameters& model, double delta)
    : config_(config), model_(model), delta_(delta) {
  TRMS_DEMAND(config.enabled());
  TRMS_DEMAND(!config.measured.empty() && config.measured.size() <= static_cast<size_t>(kNx));
  TRMS_DEMAND(delta > 0);
  // RK4 steps of at most 5 ms: the model's fastest pole (the rotors) is far
  // slower, and two steps per 10 ms sample keep the prediction error below
  // the encoder resolution.
  substeps_ = static_cast<int>(std::ceil(delta / 0.005 - 1e-9));
  if (substeps_ < 1) substeps_ = 1;
  Qd_.setZero();
  Qd_.diagonal() = config.process_noise.array().square().matrix() * delta;
  Reset(StateVector::Zero());
}

void Ekf::Reset(const StateVector& x0) {
  z_.setZero();
  z_.head<kNx>() = x0;
  P_.setZero();
  P_.diagonal() = config_.initial_std.array().square().matrix();
  x_updated_ = x0;
  failures_ = 0;
}

MeasurementVector Ekf::Select(const StateVector& x) const {
  MeasurementVector y(num_measured());
  for (int j = 0; j < num_measured(); ++j) y(j) = x(config_.measured[static_cast<size_t>(j)]);
  return y;
}

void Ekf::Update(const MeasurementVector& y) {
  TRMS_DEMAND(y.size() == num_measured());
  for (int j = 0; j < num_measured(); ++j) {
    const int i = config_.measured[static_cast<size_t>(j)];
    const double r2 = config_.measurement_noise(i) * config_.measurement_noise(i);
    const double s = P_(i, i) + r2;
    if (!(s > 0)) continue;  // an exact measurement of an exactly known channel
    const AugmentedVector K = P_.col(i) / s;
    z_ += K * (y(j) - z_(i));
    // Joseph form (I - K h') P (I - K h')' + K r2 K' with h = e_i, written out:
    // P - K P_i' - P_i K' + (P_ii + r2) K K'.
    const AugmentedVector Pi = P_.col(i);
    P_ += -K * Pi.transpose() - Pi * K.transpose() + s * K * K.transpose();
  }
  P_ = (0.5 * (P_ + P_.transpose())).eval();
  x_updated_ = z_.head<kNx>();
}

void Ekf::Predict(const InputVector& u) {
  const ParameterSet<Jet> pj = model_.Cast<Jet>();
  Jet z[kNz], uj[kNu];
  for (int i = 0; i < kNz; ++i) z[i] = Jet(z_(i), i);
  for (int i = 0; i < kNu; ++i) uj[i] = Jet(u(i));
  const double h = delta_ / substeps_;
  bool ok = true;
  for (int s = 0; s < substeps_ && ok; ++s) ok = Rk4Step(z, uj, pj, h);
  AugmentedMatrix Phi;
  AugmentedVector zn;
  for (int r = 0; r < kNz && ok; ++r) {
    zn(r) = z[r].a;
    Phi.row(r) = z[r].v.transpose();
  }
  if (!ok || !zn.allFinite() || !Phi.allFinite()) {
    ++failures_;
    P_ += Qd_;
    return;
  }
  z_ = zn;
  P_ = Phi * P_ * Phi.transpose() + Qd_;
  P_ = (0.5 * (P_ + P_.transpose())).eval();
}

}  // namespace trms

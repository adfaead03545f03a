#include "trms/estimator.h"

#include <cmath>
#include <string>

#include <ceres/jet.h>

#include "trms/errors.h"

#if defined(__GNUC__)
#define TRMS_FLATTEN __attribute__((flatten))
#else
#define TRMS_FLATTEN
#endif

namespace trms {

namespace {

// dz/dt = (f(x, u, d), 0, 0) with N = kNz: the model with d as random-walk
// states; (f(x, u, d), w, 0, 0) with N = kNz + kNd: d integrates w = d'.
template <int N>
bool AugmentedRate(const ceres::Jet<double, N>* z, const ceres::Jet<double, N>* u,
                   const ParameterSet<ceres::Jet<double, N>>& p, ceres::Jet<double, N>* dz) {
  using J = ceres::Jet<double, N>;
  const bool ok = TrmsModel()(z, u, z + kNx, p, dz);
  for (int j = 0; j < kNd; ++j) dz[kNx + j] = N > kNz ? z[kNz + j] : J(0.0);
  for (int i = kNz; i < N; ++i) dz[i] = J(0.0);
  return ok;
}

// One classical RK4 step of length h on z (the Jets carry dz/dz0).
// Flattened: GCC leaves the 10-wide Jets' vector arithmetic out of line
// (perf: ~16 % of BM_ControllerStepEkf in those calls); inlining every call
// of the step into it is faster.
template <int N>
TRMS_FLATTEN bool Rk4Step(ceres::Jet<double, N>* z, const ceres::Jet<double, N>* u,
             const ParameterSet<ceres::Jet<double, N>>& p, double h) {
  ceres::Jet<double, N> k1[N], k2[N], k3[N], k4[N], tmp[N];
  if (!AugmentedRate<N>(z, u, p, k1)) return false;
  for (int i = 0; i < N; ++i) tmp[i] = z[i] + (0.5 * h) * k1[i];
  if (!AugmentedRate<N>(tmp, u, p, k2)) return false;
  for (int i = 0; i < N; ++i) tmp[i] = z[i] + (0.5 * h) * k2[i];
  if (!AugmentedRate<N>(tmp, u, p, k3)) return false;
  for (int i = 0; i < N; ++i) tmp[i] = z[i] + h * k3[i];
  if (!AugmentedRate<N>(tmp, u, p, k4)) return false;
  for (int i = 0; i < N; ++i) z[i] += (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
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
  Qd_.diagonal().head<kNz>() = config.process_noise.array().square().matrix() * delta;
  if (config.disturbance_model == DisturbanceModel::kIntegratedRandomWalk) {
    Qd_.diagonal().tail<kNd>() = config.disturbance_rate_noise.array().square().matrix() * delta;
  }
  Reset(StateVector::Zero());
}

void Ekf::Reset(const StateVector& x0) {
  z_.setZero();
  z_.head<kNx>() = x0;
  P_.setZero();
  P_.diagonal().head<kNz>() = config_.initial_std.array().square().matrix();
  x_updated_ = x0;
  failures_ = 0;
}

void Ekf::UpdateGaussian(int i, double y, double r2) {
  const double s = P_(i, i) + r2;
  if (!(s > 0)) return;  // an exact measurement of an exactly known channel
  const FilterVector K = P_.col(i) / s;
  z_ += K * (y - z_(i));
  // Joseph form (I - K h') P (I - K h')' + K r2 K' with h = e_i, written out:
  // P - K P_i' - P_i K' + (P_ii + r2) K K'.
  const FilterVector Pi = P_.col(i);
  P_ += -K * Pi.transpose() - Pi * K.transpose() + s * K * K.transpose();
}

bool Ekf::UpdateQuantized(int i, double y, double r2, double q) {
  // u = z_i + v ~ N(m, s) under the prediction; the encoder reports that u
  // lies in the cell [y - q/2, y + q/2]. The posterior of u is that normal
  // truncated to the cell (mean m + sd mu_t, variance s v_t); z and u are
  // jointly normal, so E[z | u] = z + K (u - m), Cov[z | u] = P - s K K'
  // with K = P_i / s, and averaging over u's posterior gives
  //   z += K sd mu_t,   P += s (v_t - 1) K K'.
  // (Assumed density filtering: the moments of the exact posterior.)
  const double s = P_(i, i) + r2;
  if (!(s > 0)) return false;
  const double sd = std::sqrt(s);
  const double m = z_(i);
  const double a = (y - 0.5 * q - m) / sd, b = (y + 0.5 * q - m) / sd;
  // Z = Phi(b) - Phi(a) from the tail on the cell's side, free of cancellation.
  constexpr double kSqrtHalf = 0.7071067811865476;
  double Z;
  if (a > 0) {
    Z = 0.5 * (std::erfc(a * kSqrtHalf) - std::erfc(b * kSqrtHalf));
  } else if (b < 0) {
    Z = 0.5 * (std::erfc(-b * kSqrtHalf) - std::erfc(-a * kSqrtHalf));
  } else {
    Z = 1.0 - 0.5 * (std::erfc(-a * kSqrtHalf) + std::erfc(b * kSqrtHalf));
  }
  if (!(Z > 1e-9)) return false;
  constexpr double kInvSqrt2Pi = 0.3989422804014327;
  const double pa = kInvSqrt2Pi * std::exp(-0.5 * a * a), pb = kInvSqrt2Pi * std::exp(-0.5 * b * b);
  const double mu_t = (pa - pb) / Z;
  double v_t = 1.0 + (a * pa - b * pb) / Z - mu_t * mu_t;
  if (!(v_t > 0 && std::isfinite(mu_t))) return false;
  if (v_t > 1.0) v_t = 1.0;  // rounding: truncation never adds variance
  const FilterVector K = P_.col(i) / s;
  z_ += K * (sd * mu_t);
  P_ += (s * (v_t - 1.0)) * K * K.transpose();
  return true;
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
    const double q = config_.quantization_step(i);
    if (q > 0 && UpdateQuantized(i, y(j), r2, q)) continue;
    // Unquantised, or the prediction lies so far from the reported cell that
    // the truncation is numerically empty: the Gaussian update with the
    // quantisation's variance q^2/12 added.
    UpdateGaussian(i, y(j), r2 + q * q / 12.0);
  }
  P_ = (0.5 * (P_ + P_.transpose())).eval();
  x_updated_ = z_.head<kNx>();
}

void Ekf::Predict(const InputVector& u) {
  // The random walk keeps the 8-state Jets (w = 0 and out of P): the
  // integrated random walk's two extra derivatives would cost every step.
  if (config_.disturbance_model == DisturbanceModel::kIntegratedRandomWalk) {
    PredictN<kNf>(u);
  } else {
    PredictN<kNz>(u);
  }
}

template <int N>
void Ekf::PredictN(const InputVector& u) {
  using Jet = ceres::Jet<double, N>;
  const ParameterSet<Jet> pj = model_.Cast<Jet>();
  Jet z[N], uj[kNu];
  for (int i = 0; i < N; ++i) z[i] = Jet(z_(i), i);
  for (int i = 0; i < kNu; ++i) uj[i] = Jet(u(i));
  const double h = delta_ / substeps_;
  bool ok = true;
  for (int s = 0; s < substeps_ && ok; ++s) ok = Rk4Step<N>(z, uj, pj, h);
  Eigen::Matrix<double, N, N> Phi;
  Eigen::Matrix<double, N, 1> zn;
  for (int r = 0; r < N && ok; ++r) {
    zn(r) = z[r].a;
    Phi.row(r) = z[r].v.transpose();
  }
  auto Pn = P_.template topLeftCorner<N, N>();
  if (!ok || !zn.allFinite() || !Phi.allFinite()) {
    ++failures_;
    Pn += Qd_.template topLeftCorner<N, N>();
    return;
  }
  z_.template head<N>() = zn;
  const Eigen::Matrix<double, N, N> Pp = Phi * Pn * Phi.transpose() + Qd_.template topLeftCorner<N, N>();
  Pn = 0.5 * (Pp + Pp.transpose());
}

}  // namespace trms

// The residual of one multiple-shooting segment, for `trms identify`.
//
// A log is cut into segments [k_b, k_e] of samples. Segment j has its own
// initial state s_j (a Ceres parameter block of 6) and shares the scaled
// parameter vector theta (29; p_i = scale_i theta_i) with every segment of
// every log. From s_j the one templated TrmsModel is integrated by the
// fixed-step RK4 of simulator.h (`substeps` steps per sample, input held
// constant over each sample: the log's zero-order hold), giving x(t_k), and
//
//   measurement residuals  r_{k,c} = rho~((x_c(t_k) - y_c(t_k)) / sigma_c)
//       for k = k_b .. k_e - 1 (and k_e for the last segment of a log) and
//       every measured channel c (any subset of the six states);
//   continuity residuals   r_i = (x_i(t_{k_e}) - s_{j+1,i}) / sigma^cont_i
//       tying the segment's end to the next segment's start.
//
// rho~ is the robust loss applied per sample: r~ = r sqrt(rho(r^2) / r^2), so
// that sum r~^2 = sum rho(r^2). (A ceres::LossFunction acts on the squared norm
// of a whole residual block; a segment block holds hundreds of samples, so an
// outlier would down-weight its whole segment. Per-sample it down-weights the
// outlier only.) Huber: rho(s) = s for s <= a^2, 2 a sqrt(s) - a^2 beyond;
// Cauchy: rho(s) = a^2 log(1 + s / a^2); a = loss_scale in units of sigma.
//
// Derivatives are exact: SegmentFunctor is differentiated by
// ceres::AutoDiffCostFunction (one forward pass of Jet<double, 6 + 24>, or of
// Jet<double, 6 + 29> with more than 24 free parameters).
// ShootingSegmentCost adds the continuity term's dependence on s_{j+1}, which
// is linear (-1 / sigma^cont_i on the diagonal), outside the Jet, so the Jet
// carries 30 (35) directions instead of 36 (41).
#pragma once

#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/jet.h>

#include "trms/log.h"
#include "trms/model.h"
#include "trms/parameters.h"
#include "trms/simulator.h"

namespace trms {

// Robust loss on the measurement residuals (per sample; see above).
enum class LossType { kNone, kHuber, kCauchy };
const char* LossTypeName(LossType t);     // "none", "huber", "cauchy"
LossType ParseLossType(const std::string& name);  // throws InputError

// r~ = r sqrt(rho(r^2) / r^2) for the loss `type` with scale a > 0.
template <typename T>
T RobustResidual(const T& r, LossType type, double a) {
  using std::abs;
  using std::log1p;
  using std::sqrt;
  switch (type) {
    case LossType::kNone:
      return r;
    case LossType::kHuber: {
      // Piecewise by definition: quadratic inside [-a, a], linear cost outside.
      const T ar = abs(r);
      if (!(ar > T(a))) return r;
      return r * (sqrt(T(2.0 * a) * ar - T(a * a)) / ar);
    }
    case LossType::kCauchy: {
      const T z = r * r / T(a * a);
      // sqrt(log(1 + z) / z) = 1 - z/4 + O(z^2): the series avoids 0/0 at r = 0.
      if (z < T(1e-8)) return r * (T(1) - z / T(4));
      return r * sqrt(log1p(z) / z);
    }
  }
  return r;
}

// The value of a scalar (the real part of a Jet).
inline double ScalarValue(double v) { return v; }
template <typename T, int N>
double ScalarValue(const ceres::Jet<T, N>& v) {
  return v.a;
}

// Size of the parameter block when at most this many parameters are free (the
// default set has 24): the Jet then carries 6 + 24 = 30 directions instead of
// 6 + 29 = 35, and one RK4 step of the model costs ~25 % less (measured:
// ~43 vs ~60 us). With more free parameters the block holds all 29.
constexpr int kCompactBlock = 24;
// The next size, for the default set of a voltage-input model with
// asymmetric propellers (24 + kum, kut + 6 negative-speed coefficients).
constexpr int kMediumBlock = 32;

inline std::array<int, kNumParameters> IdentitySlots() {
  std::array<int, kNumParameters> s{};
  for (int i = 0; i < kNumParameters; ++i) s[i] = i;
  return s;
}

// Everything one segment's residual needs. The log is referenced, not copied:
// it must outlive the cost function.
struct SegmentData {
  const Log* log = nullptr;
  size_t k_begin = 0;          // first sample (the segment's initial state s_j is at t[k_begin])
  size_t k_end = 0;            // last sample (the next segment starts here), k_end > k_begin
  bool measure_last = false;   // also compare sample k_end (the log's last segment)
  bool continuity = false;     // tie x(t[k_end]) to the next segment's start
  int num_channels = 0;        // measured channels used, in channels[0 .. num_channels)
  std::array<int, kNx> channels{};
  std::array<double, kNx> inv_sigma{};             // 1 / sigma_c per state index [1/unit]
  std::array<double, kNx> inv_sigma_continuity{};  // 1 / sigma^cont_i per state index
  int substeps = 1;            // RK4 steps per sample interval
  LossType loss = LossType::kNone;
  double loss_scale = 2.0;     // a, in units of sigma
  // The parameter block theta (block_size = kNumParameters or kCompactBlock):
  // parameter i is theta[slot[i]], or constant[i] where slot[i] = -1.
  int block_size = kNumParameters;
  std::array<int, kNumParameters> slot = IdentitySlots();
  Parameters constant{};
  std::array<double, kNumParameters> scale{};    // p_i = scale_i theta_i, or
  std::array<bool, kNumParameters> log_scale{};  // p_i = scale_i exp(theta_i) where true

  int NumMeasurementSamples() const {
    return static_cast<int>(k_end - k_begin) + (measure_last ? 1 : 0);
  }
  int NumMeasurementResiduals() const { return NumMeasurementSamples() * num_channels; }
  int NumResiduals() const { return NumMeasurementResiduals() + (continuity ? kNx : 0); }
};

// The autodiffed part: residuals = [measurement residuals (sample-major, then
// channel); continuity ? inv_sigma_continuity_i x_i(t[k_end]) : nothing].
class SegmentFunctor {
 public:
  explicit SegmentFunctor(const SegmentData& data) : data_(data) {}

  template <typename T>
  bool operator()(const T* s, const T* theta, T* residuals) const {
    const Log& log = *data_.log;
    using std::exp;
    ParameterSet<T> p;
    p.structure = data_.constant.structure;
    for (int i = 0; i < kNumParameters; ++i) {
      const int k = data_.slot[i];
      if (k < 0) {
        p[i] = T(data_.constant[i]);
      } else {
        p[i] = data_.log_scale[i] ? T(data_.scale[i]) * exp(theta[k]) : T(data_.scale[i]) * theta[k];
      }
    }
    // Outside the physical domain (e.g. M not positive definite at some pitch
    // in [-pi/2, pi/2], even if not along this log) the residual is undefined:
    // Ceres then rejects the step, so the fit never leaves the domain and its
    // result is always a valid parameter file.
    Parameters value;
    value.structure = p.structure;
    for (int i = 0; i < kNumParameters; ++i) value[i] = ScalarValue(p[i]);
    if (!ValidateParameters(value).empty()) return false;
    T x[kNx];
    for (int i = 0; i < kNx; ++i) x[i] = s[i];
    T u[kNu];
    T d[kNd] = {T(0), T(0)};
    int row = 0;
    auto measure = [&](size_t k) {
      for (int c = 0; c < data_.num_channels; ++c) {
        const int ch = data_.channels[c];
        const T r = (x[ch] - T(log.x[k](ch))) * T(data_.inv_sigma[ch]);
        residuals[row++] = RobustResidual(r, data_.loss, data_.loss_scale);
      }
    };
    const TrmsModel model;
    for (size_t k = data_.k_begin; k < data_.k_end; ++k) {
      measure(k);
      for (int j = 0; j < kNu; ++j) u[j] = T(log.u[k](j));
      if (log.has_disturbance) {
        for (int j = 0; j < kNd; ++j) d[j] = T(log.d[k](j));
      }
      const double h = (log.t[k + 1] - log.t[k]) / data_.substeps;
      for (int n = 0; n < data_.substeps; ++n) {
        if (!Rk4Step(model, p, u, d, h, x)) return false;
      }
    }
    if (data_.measure_last) measure(data_.k_end);
    if (data_.continuity) {
      for (int i = 0; i < kNx; ++i) residuals[row + i] = x[i] * T(data_.inv_sigma_continuity[i]);
    }
    return true;
  }

  const SegmentData& data() const { return data_; }

 private:
  SegmentData data_;
};

// The cost of one segment. Parameter blocks: s_j (6), theta (data.block_size)
// and, when data.continuity, s_{j+1} (6).
class ShootingSegmentCost final : public ceres::CostFunction {
 public:
  explicit ShootingSegmentCost(const SegmentData& data);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  std::unique_ptr<ceres::CostFunction> inner_;  // AutoDiffCostFunction<SegmentFunctor, ...>
  int num_measurement_ = 0;
  bool continuity_ = false;
  std::array<double, kNx> inv_sigma_continuity_{};
};

// The least-squares fit of a segment's initial state alone, every parameter a
// constant of `data` (slot -1 for all): the Jets carry the 6 state
// directions only. Used for the initial states of held-out logs
// (EstimateInitialState) and the k-step prediction's restarts (PredictKStep).
struct SegmentStateFit {
  StateVector x = StateVector::Zero();  // the solved state (the guess if no step was taken)
  bool converged = false;  // Ceres reports CONVERGENCE
  bool improved = false;   // no FAILURE, at least one iteration, cost not above the start's
  std::string message;     // Ceres' summary message
};
SegmentStateFit FitSegmentState(const SegmentData& data, const StateVector& guess,
                                int max_iterations);

// The same fit on several windows of one log at once, one initial state per
// window (no continuity between them), with one encoder offset per listed
// channel (alpha_v and/or alpha_h; y_logged = x + offset, offsets.h) shared by
// all windows, started at 0: a held-out log's arbitrary encoder zero
// (EstimateInitialState). Windows short enough for a free run of the
// parameters fixed let the whole log pin the offsets even when the plant is
// open-loop unstable, and without rates or rotor speeds in the log. The
// standard errors are the offsets' block of s^2 (J^T J)^-1 over all unknowns
// (ceres::Covariance), s^2 the residual variance.
struct MultiSegmentStateFit {
  std::vector<StateVector> x;  // per window: the solved initial state
  bool converged = false;      // Ceres reports CONVERGENCE
  std::string message;         // Ceres' summary message
  // The offsets [rad] and their standard errors (NaN where not determined),
  // in the order of the channels.
  std::vector<double> offsets, offset_std_errors;
};
MultiSegmentStateFit FitSegmentStatesAndOffsets(const std::vector<SegmentData>& segments,
                                                const std::vector<StateVector>& guesses,
                                                const std::vector<int>& offset_channels,
                                                int max_iterations);

}  // namespace trms

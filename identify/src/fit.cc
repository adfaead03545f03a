#include "trms/fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <set>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/manifold.h>
#include <Eigen/Cholesky>
#include <Eigen/QR>

#include "trms/errors.h"
#include "trms/excitation.h"
#include "trms/io.h"
#include "trms/offsets.h"
#include "trms/speed_scale.h"
#include "trms/symmetric_eigen.h"

#include "speed_scale_block.h"
#include "stagnation_rule.h"

namespace trms {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// s^2 above which a converged fit is a failure (residual RMS 10 x the noise).
constexpr double kFailedResidualVariance = 100;

std::vector<std::string> SplitList(const std::string& list) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream ss(list);
  while (std::getline(ss, field, ',')) {
    const size_t b = field.find_first_not_of(" \t");
    const size_t e = field.find_last_not_of(" \t");
    out.push_back(b == std::string::npos ? "" : field.substr(b, e - b + 1));
  }
  return out;
}

int ParameterByName(const std::string& flag, const std::string& name) {
  const int idx = ParameterIndexOf(name);
  if (idx < 0) {
    std::string known;
    for (const auto& info : ParameterTable()) known += std::string(known.empty() ? "" : ",") + info.name;
    throw InputError(flag + ": unknown parameter '" + name + "' (parameters: " + known + ")");
  }
  return idx;
}

std::string Fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

// ---------------------------------------------------------------------------
// Parameter specification

ParameterSpec ParameterSpec::Default(const ModelStructure& structure) {
  ParameterSpec s;
  for (int i = 0; i < kNumParameters; ++i) {
    const ParameterInfo& info = ParameterTable()[i];
    s.free[i] = info.free_by_default && structure.IsActive(i);
    // A voltage model's torque scale: set by b2, held at its start.
    if (structure.input == InputKind::kVoltage && i == kB2) s.free[i] = false;
    s.lower[i] = info.lower;
    s.upper[i] = info.upper;
    s.lower_open[i] = info.lower_open;
  }
  return s;
}

std::vector<int> ParameterSpec::FreeIndices() const {
  std::vector<int> out;
  for (int i = 0; i < kNumParameters; ++i) {
    if (free[i]) out.push_back(i);
  }
  return out;
}

int ParameterSpec::NumFree() const { return static_cast<int>(FreeIndices().size()); }

void SetFreeList(const std::string& flag, const std::string& list, ParameterSpec* spec) {
  std::array<bool, kNumParameters> free{};
  for (const std::string& name : SplitList(list)) {
    const int idx = ParameterByName(flag, name);
    if (idx == kEpsF) {
      throw InputError(flag + ": eps_f is the friction smoothing, a model setting; it is never fitted");
    }
    free[idx] = true;
  }
  spec->free = free;
}

void SetFixList(const std::string& flag, const std::string& list, ParameterSpec* spec) {
  for (int i : ParameterList(flag, list)) spec->free[i] = false;
}

std::vector<int> ParameterList(const std::string& flag, const std::string& list) {
  std::vector<int> out;
  for (const std::string& name : SplitList(list)) out.push_back(ParameterByName(flag, name));
  return out;
}

void ApplyBound(const std::string& text, ParameterSpec* spec) {
  const size_t eq = text.find('=');
  const size_t colon = text.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos) {
    throw InputError("`bound`: '" + text + "' is not NAME=LO:HI (either side may be empty)");
  }
  const int idx = ParameterByName("`bound`", text.substr(0, eq));
  const ParameterInfo& info = ParameterTable()[idx];
  auto parse = [&](const std::string& field, double fallback) {
    if (field.empty()) return fallback;
    char* end = nullptr;
    const double v = std::strtod(field.c_str(), &end);
    if (*end != '\0' || !std::isfinite(v)) {
      throw InputError("`bound` " + text + ": '" + field + "' is not a finite number");
    }
    return v;
  };
  const double lo = parse(text.substr(eq + 1, colon - eq - 1), spec->lower[idx]);
  const double hi = parse(text.substr(colon + 1), spec->upper[idx]);
  if (!(lo < hi)) throw InputError("`bound` " + text + ": needs LO < HI");
  if (lo < info.lower || hi > info.upper) {
    throw InputError("`bound` " + text + ": bounds may narrow the physical domain of " +
                     info.name + " [" + FormatDouble(info.lower) + ", " + FormatDouble(info.upper) +
                     "], not widen it");
  }
  spec->lower[idx] = lo;
  spec->upper[idx] = hi;
  // A user's bound is closed; the domain's open bound stays open when kept.
  spec->lower_open[idx] = info.lower_open && lo == info.lower;
}

void CheckStartInBounds(const Parameters& start, const ParameterSpec& spec,
                        const std::string& source) {
  for (int i = 0; i < kNumParameters; ++i) {
    const double v = start[i];
    const bool low_ok = spec.lower_open[i] ? v > spec.lower[i] : v >= spec.lower[i];
    if (!std::isfinite(v) || !low_ok || v > spec.upper[i]) {
      throw InputError(source + ": " + ParameterTable()[i].name + " = " + FormatDouble(v) +
                       " is outside its bounds " + (spec.lower_open[i] ? "(" : "[") +
                       FormatDouble(spec.lower[i]) + ", " + FormatDouble(spec.upper[i]) + "]" +
                       " (change the start or `bound`)");
    }
  }
}

const char* LinearSolverName(LinearSolver s) {
  switch (s) {
    case LinearSolver::kSparseSchur: return "sparse_schur";
    case LinearSolver::kDenseSchur: return "dense_schur";
    case LinearSolver::kIterativeSchur: return "iterative_schur";
    case LinearSolver::kSparseNormalCholesky: return "sparse_normal_cholesky";
  }
  return "?";
}

LinearSolver ParseLinearSolver(const std::string& name) {
  if (name == "sparse_schur") return LinearSolver::kSparseSchur;
  if (name == "dense_schur") return LinearSolver::kDenseSchur;
  if (name == "iterative_schur") return LinearSolver::kIterativeSchur;
  if (name == "sparse_normal_cholesky") return LinearSolver::kSparseNormalCholesky;
  throw InputError("`linear_solver`: unknown solver '" + name +
                   "' (expected sparse_schur, dense_schur, iterative_schur or sparse_normal_cholesky)");
}

const char* FitStatusName(FitStatus s) {
  switch (s) {
    case FitStatus::kConverged: return "converged";
    case FitStatus::kIterationLimit: return "iteration_limit";
    case FitStatus::kFailed: return "failed";
  }
  return "?";
}

const char* RecentringName(Recentring r) {
  switch (r) {
    case Recentring::kNone: return "none";
    case Recentring::kRepeated: return "repeated";
    case Recentring::kRepeatFailed: return "repeat_failed";
  }
  return "?";
}

bool LooseContinuityRatioValid(double loose_ratio, double continuity_sigma_ratio) {
  return loose_ratio == 0 || (loose_ratio >= continuity_sigma_ratio && loose_ratio <= 1);
}

bool FitOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(std::isfinite(segment_seconds) && segment_seconds > 0)) return fail("segment must be > 0 s");
  if (substeps < 1 || substeps > 1000) return fail("substeps must be in [1, 1000]");
  if (num_threads < 1) return fail("threads must be >= 1");
  if (max_iterations < 1) return fail("max iterations must be >= 1");
  if (!(function_tolerance > 0 && parameter_tolerance > 0 && gradient_tolerance > 0))
    return fail("tolerances must be > 0");
  if (!(std::isfinite(loss_scale) && loss_scale > 0)) return fail("loss scale must be > 0");
  for (int i = 0; i < kNx; ++i) {
    if (!(std::isfinite(noise_sigma[i]) && noise_sigma[i] >= 0))
      return fail(std::string("noise level of ") + StateName(i) + " must be >= 0");
    if (!(std::isfinite(quantization[i]) && quantization[i] >= 0))
      return fail(std::string("`quantization` of ") + StateName(i) + " must be >= 0");
    if (fit_offsets[i] && !OffsetChannelAllowed(i))
      return fail(std::string("`fit_offsets`: ") + StateName(i) + " is not an encoder angle");
    if (fit_speed_scale[i] && !SpeedScaleChannelAllowed(i))
      return fail(std::string("`fit_speed_scale`: ") + StateName(i) + " is not a rotor speed");
    if (!(std::isfinite(speed_scale_start[i]) && speed_scale_start[i] >= 0))
      return fail(std::string("`speed_scale_start` of ") + StateName(i) + " must be >= 0");
  }
  for (int i : first_stage_hold) {
    if (i < 0 || i >= kNumParameters) return fail("`first_stage_hold`: no parameter " + std::to_string(i));
  }
  if (!(continuity_sigma_ratio > 0 && continuity_sigma_ratio <= 1))
    return fail("continuity sigma ratio must be in (0, 1]");
  if (!LooseContinuityRatioValid(loose_continuity_ratio, continuity_sigma_ratio))
    return fail("loose continuity ratio must be 0 (off) or in [continuity sigma ratio, 1]");
  if (!(identifiability_threshold > 0 && std::isfinite(identifiability_threshold)))
    return fail("identifiability threshold must be > 0");
  if (!(rank_tolerance > 0 && rank_tolerance < 1)) return fail("rank tolerance must be in (0, 1)");
  return true;
}

bool FitResult::IsIdentifiable(int parameter) const {
  return std::find(unidentifiable.begin(), unidentifiable.end(), parameter) == unidentifiable.end();
}

// ---------------------------------------------------------------------------
// Noise levels and state guesses

double EstimateNoiseSigma(const std::vector<double>& y) {
  if (y.size() < 3) return 0;
  std::vector<double> d2(y.size() - 2);
  for (size_t k = 1; k + 1 < y.size(); ++k) d2[k - 1] = y[k + 1] - 2 * y[k] + y[k - 1];
  auto median = [](std::vector<double> v) {
    const size_t mid = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(mid), v.end());
    return v[mid];
  };
  const double m = median(d2);
  for (double& v : d2) v = std::abs(v - m);
  return 1.4826 * median(d2) / std::sqrt(6.0);
}

double CombinedNoiseLevel(double given, double estimated, double q) {
  const double quant = q / std::sqrt(12.0);
  if (given > 0) return std::sqrt(given * given + quant * quant);
  return std::max(estimated, quant);
}

namespace {

// Local quadratic least-squares fit of channel `c` around sample k over
// [t_k - half, t_k + half]: value and slope at t_k.
void LocalQuadratic(const Log& log, int c, size_t k, double half, double* value, double* slope) {
  size_t lo = k, hi = k;
  while (lo > 0 && log.t[k] - log.t[lo - 1] <= half) --lo;
  while (hi + 1 < log.size() && log.t[hi + 1] - log.t[k] <= half) ++hi;
  if (hi - lo < 2) {
    // Too few points for a quadratic: the sample and a one-sided difference.
    *value = log.x[k](c);
    const size_t a = k > 0 ? k - 1 : k, b = k + 1 < log.size() ? k + 1 : k;
    *slope = b > a ? (log.x[b](c) - log.x[a](c)) / (log.t[b] - log.t[a]) : 0.0;
    return;
  }
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (size_t j = lo; j <= hi; ++j) {
    const double tau = log.t[j] - log.t[k];
    const Eigen::Vector3d phi(1.0, tau, tau * tau);
    A += phi * phi.transpose();
    rhs += phi * log.x[j](c);
  }
  const Eigen::Vector3d coef = A.ldlt().solve(rhs);
  *value = coef(0);
  *slope = coef(1);
}

// Steady rotor speed of k w|w| + B w = tau.
double SteadyRotorSpeed(double k, double B, double tau) {
  const double a = std::abs(tau);
  double w = 0;
  if (k > 0) {
    w = (-B + std::sqrt(B * B + 4 * k * a)) / (2 * k);
  } else if (B > 0) {
    w = a / B;
  }
  return tau < 0 ? -w : w;
}

}  // namespace

std::vector<StateVector> GuessStates(const Log& log, const Parameters& p) {
  const size_t n = log.size();
  std::vector<StateVector> g(n, StateVector::Zero());
  constexpr double kHalfWindow = 0.05;  // [s]: +-5 samples at 100 Hz
  for (int c = 0; c < kNx; ++c) {
    if (!log.measured[c]) continue;
    for (size_t k = 0; k < n; ++k) {
      double value = 0, slope = 0;
      LocalQuadratic(log, c, k, kHalfWindow, &value, &slope);
      g[k](c) = value;
      // The slope of a measured angle is the guess of its unmeasured rate.
      if (c < 2 && !log.measured[c + 2]) g[k](c + 2) = slope;
    }
  }
  // Unmeasured angles: the integrated rate (measured or 0) from 0 / ah0.
  for (int c = 0; c < 2; ++c) {
    if (log.measured[c]) continue;
    g[0](c) = c == kAlphaV ? 0.0 : p.ah0;
    for (size_t k = 1; k < n; ++k) {
      g[k](c) = g[k - 1](c) + 0.5 * (g[k - 1](c + 2) + g[k](c + 2)) * (log.t[k] - log.t[k - 1]);
    }
  }
  // Unmeasured rotor speeds: each rotor's own equation, RK4 on the ZOH input.
  // (The model's actuator gives the torque of a voltage log; an asymmetric
  // propeller's drag takes its negative-speed branch where w < 0.) The
  // substeps keep h x the rotor's rate (B + 2 k |w|) / I within RK4's
  // stability interval; a rotor that settles in a small fraction of the sample
  // (a start with a tiny inertia: rate dt > kSettled) follows its steady
  // speed instead, where RK4's fixed 4 substeps had overflowed to NaN.
  constexpr double kStableStep = 2.0;  // h x rate (RK4: stable to 2.78)
  constexpr double kSettled = 2000.0;  // rate dt: exp(-2000), settled
  const double inertia[2] = {p.a7, p.a6};
  const double drag[2] = {p.ktv, p.kth};
  const double drag_back[2] = {p.structure.IsActive(kKtvNeg) ? p.ktv_neg : p.ktv,
                               p.structure.IsActive(kKthNeg) ? p.kth_neg : p.kth};
  const double visc[2] = {p.Bmr, p.Btr};
  const bool volts = p.structure.input == InputKind::kVoltage;
  const double gain[2] = {p.kum, p.kut};
  for (int r = 0; r < 2; ++r) {
    const int c = kOmegaM + r;
    if (log.measured[c]) continue;
    auto torque = [&](size_t k) { return volts ? gain[r] * log.u[k](r) : log.u[k](r); };
    const double tau0 = torque(0);
    double w = SteadyRotorSpeed(tau0 < 0 ? drag_back[r] : drag[r], visc[r], tau0);
    auto f = [&](double wv, double tau) {
      const double k_drag = wv < 0 ? drag_back[r] : drag[r];
      return (tau - k_drag * wv * std::abs(wv) - visc[r] * wv) / inertia[r];
    };
    for (size_t k = 0; k < n; ++k) {
      g[k](c) = w;
      if (k + 1 == n) break;
      const double tau = torque(k);
      const double dt = log.t[k + 1] - log.t[k];
      const double w_ss = SteadyRotorSpeed(tau < 0 ? drag_back[r] : drag[r], visc[r], tau);
      const double rate =
          (visc[r] + 2 * std::max(drag[r], drag_back[r]) * std::max(std::abs(w), std::abs(w_ss))) /
          inertia[r];
      if (!(rate * dt <= kSettled)) {
        w = w_ss;
        continue;
      }
      const int sub = std::max(4, static_cast<int>(std::ceil(rate * dt / kStableStep)));
      const double h = dt / sub;
      for (int s = 0; s < sub; ++s) {
        const double k1 = f(w, tau), k2 = f(w + 0.5 * h * k1, tau), k3 = f(w + 0.5 * h * k2, tau),
                     k4 = f(w + h * k3, tau);
        w += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
    }
  }
  return g;
}

// ---------------------------------------------------------------------------
// The fit

namespace {

// A run of FitProblem::blocks: a log's segment states or encoder offsets.
struct BlockSpan {
  double* ptr = nullptr;
  size_t n = 0;
  double* data() const { return ptr; }
  size_t size() const { return n; }
  bool empty() const { return n == 0; }
  double* begin() const { return ptr; }
  double* end() const { return ptr + n; }
  double& operator[](size_t i) const { return ptr[i]; }
};

// A log prepared for the problem: channels, noise levels, segments, states.
struct PreparedLog {
  const Log* log = nullptr;
  std::string name;
  std::array<bool, kNx> channels{};
  std::array<double, kNx> sigma{};
  std::array<bool, kNx> estimated{};
  // Continuity level per state before FitOptions::continuity_sigma_ratio:
  // the channel's noise level, or the typical one of an unmeasured state.
  std::array<double, kNx> continuity_level{};
  std::vector<size_t> bounds;  // segment boundaries b_0 = 0 < ... < b_S = n - 1
  BlockSpan states;  // 6 per segment (Ceres parameter blocks)
  std::vector<int> offset_channels;  // encoder offsets (offsets.h), in this order
  BlockSpan offsets;                 // their values [rad] (one Ceres block when non-empty)
  size_t NumSegments() const { return bounds.size() - 1; }
  double* State(size_t j) { return states.data() + kNx * j; }
};

double MedianDt(const Log& log) {
  std::vector<double> dt(log.size() - 1);
  for (size_t k = 0; k + 1 < log.size(); ++k) dt[k] = log.t[k + 1] - log.t[k];
  std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

double InputStd(const Log& log, int j) {
  double mean = 0;
  for (const auto& u : log.u) mean += u(j);
  mean /= static_cast<double>(log.size());
  double var = 0;
  for (const auto& u : log.u) var += (u(j) - mean) * (u(j) - mean);
  return std::sqrt(var / static_cast<double>(log.size()));
}

std::string JoinNames(const std::vector<int>& idx) {
  std::string s;
  for (int i : idx) s += std::string(s.empty() ? "" : ", ") + ParameterTable()[i].name;
  return s;
}

// Segment layout: samples per segment from the median sample time; the last
// segment takes the remainder.
std::vector<size_t> SegmentBounds(size_t n, size_t per_segment) {
  const size_t segments = std::max<size_t>(1, (n - 1) / per_segment);
  std::vector<size_t> b(segments + 1);
  for (size_t j = 0; j < segments; ++j) b[j] = j * per_segment;
  b[segments] = n - 1;
  return b;
}

// Progress lines, and the statistical stopping rule (stagnation_rule.h).
class FitCallback : public ceres::IterationCallback {
 public:
  FitCallback(std::function<void(const FitIteration&)> fn, double stagnation, int count,
              double cost_floor)
      : fn_(std::move(fn)), rule_(stagnation, count, cost_floor) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (fn_) {
      FitIteration it;
      it.iteration = s.iteration;
      it.cost = s.cost;
      it.cost_change = s.cost_change;
      it.gradient_max_norm = s.gradient_max_norm;
      it.step_norm = s.step_norm;
      it.trust_region_radius = s.trust_region_radius;
      it.linear_solver_iterations = s.linear_solver_iterations;
      it.seconds = s.cumulative_time_in_seconds;
      it.successful = s.step_is_successful;
      fn_(it);
    }
    if (s.iteration > 0 && s.step_is_successful && rule_.Stop(s.cost, s.cost_change)) {
      stopped_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  bool stopped() const { return stopped_; }

 private:
  std::function<void(const FitIteration&)> fn_;
  StagnationRule rule_;
  bool stopped_ = false;
};

ceres::SparseLinearAlgebraLibraryType SparseLibrary() {
  return ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ? ceres::SUITE_SPARSE
                                                                               : ceres::EIGEN_SPARSE;
}

// Noise levels of the logs: given, or estimated with a floor (a noise-free
// channel would otherwise get an infinite weight).
void SetNoiseLevels(const FitOptions& o, std::vector<PreparedLog>* logs,
                    std::vector<std::string>* warnings) {
  for (PreparedLog& pl : *logs) {
    for (int c = 0; c < kNx; ++c) {
      if (!pl.channels[c]) continue;
      if (o.noise_sigma[c] > 0) {
        pl.sigma[c] = CombinedNoiseLevel(o.noise_sigma[c], 0, o.quantization[c]);
        continue;
      }
      std::vector<double> y(pl.log->size());
      for (size_t k = 0; k < y.size(); ++k) y[k] = pl.log->x[k](c);
      const double floor = 1e-9 * NoiseScale(c);
      double s = CombinedNoiseLevel(0, EstimateNoiseSigma(y), o.quantization[c]);
      if (!(s > floor)) {
        warnings->push_back("log " + pl.name + ": channel " + StateName(c) +
                            " looks noise-free (estimated sigma " + Fmt(s) + " " + StateUnit(c) +
                            "); its weight uses the floor " + Fmt(floor) +
                            "; give `noise_sigma` of " + StateName(c));
        s = floor;
      }
      pl.sigma[c] = s;
      pl.estimated[c] = true;
    }
  }
  // Reference level per state for the continuity weights of unmeasured states.
  std::array<double, kNx> ref{};
  std::vector<double> normalised;
  for (int c = 0; c < kNx; ++c) {
    std::vector<double> v;
    for (const PreparedLog& pl : *logs) {
      if (pl.channels[c]) v.push_back(pl.sigma[c]);
    }
    if (!v.empty()) {
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      ref[c] = v[v.size() / 2];
      normalised.push_back(ref[c] / NoiseScale(c));
    }
  }
  std::nth_element(normalised.begin(), normalised.begin() + static_cast<long>(normalised.size() / 2),
                   normalised.end());
  const double typical = normalised[normalised.size() / 2];
  for (int c = 0; c < kNx; ++c) {
    if (ref[c] == 0) ref[c] = typical * NoiseScale(c);
  }
  for (PreparedLog& pl : *logs) {
    for (int c = 0; c < kNx; ++c) {
      pl.continuity_level[c] = pl.channels[c] ? pl.sigma[c] : ref[c];
    }
  }
}

// Checks the logs against the options and prepares them; throws InputError.
std::vector<PreparedLog> PrepareLogs(const std::vector<FitLog>& logs, const ParameterSpec& spec,
                                     const FitOptions& o, std::vector<std::string>* warnings) {
  if (logs.empty()) throw InputError("`logs`: no log to fit");
  std::vector<PreparedLog> out;
  std::array<bool, kNx> present{};
  std::set<std::string> names;
  for (const FitLog& fl : logs) {
    TRMS_DEMAND(fl.log != nullptr);
    const Log& log = *fl.log;
    if (!names.insert(fl.name).second) throw InputError("identify: two logs named " + fl.name);
    PreparedLog pl;
    pl.log = fl.log;
    pl.name = fl.name;
    if (log.size() < 2) throw InputError(log.source + ": fewer than 2 rows");
    const double duration = log.t.back() - log.t.front();
    const double dt = MedianDt(log);
    if (duration + 0.5 * dt < o.segment_seconds) {
      throw InputError(log.source + ": the log lasts " + Fmt(duration) +
                       " s, shorter than one shooting segment (`segment_seconds` " +
                       Fmt(o.segment_seconds) + " s); give a longer log or a shorter `segment_seconds`");
    }
    int used = 0;
    for (int c = 0; c < kNx; ++c) {
      pl.channels[c] = log.measured[c] && o.use_channel[c];
      present[c] = present[c] || pl.channels[c];
      used += pl.channels[c] ? 1 : 0;
      if (pl.channels[c] && o.fit_offsets[c]) pl.offset_channels.push_back(c);
    }
    if (used == 0) {
      throw InputError(log.source + ": none of the channels used in the fit is in this log");
    }
    const size_t per_segment =
        std::max<size_t>(1, static_cast<size_t>(std::llround(o.segment_seconds / dt)));
    pl.bounds = SegmentBounds(log.size(), per_segment);
    out.push_back(std::move(pl));
  }
  for (int c = 0; c < kNx; ++c) {
    if (o.channels_explicit && o.use_channel[c] && !present[c]) {
      throw InputError(std::string("`use_channel`: channel ") + StateName(c) +
                       " is missing in every log");
    }
    if (o.quantization[c] > 0 && !present[c]) {
      throw InputError(std::string("`quantization`: channel ") + StateName(c) +
                       " is not in any log used in the fit");
    }
    if (o.fit_speed_scale[c] && !present[c]) {
      throw InputError(std::string("`fit_speed_scale`: channel ") + StateName(c) +
                       " is not in any log used in the fit");
    }
    if (o.fit_offsets[c] && !present[c]) {
      throw InputError(std::string("`fit_offsets`: channel ") + StateName(c) +
                       " is not in any log used in the fit");
    }
    if (o.noise_sigma[c] > 0 && !present[c]) {
      throw InputError(std::string("`noise_sigma`: channel ") + StateName(c) +
                       " is not in any log used in the fit");
    }
  }
  for (int c : {kAlphaV, kAlphaH}) {
    if (!present[c]) {
      throw InputError(std::string("identify: the output ") + StateName(c) +
                       " is missing in every log; the angles y = (alpha_v, alpha_h) must be "
                       "measured in at least one log");
    }
  }
  // Excitation: constant inputs carry (almost) no information.
  constexpr double kConstantInput = 1e-9;  // [N m] input std below which it is constant
  std::array<bool, kNu> excited{};
  for (const PreparedLog& pl : out) {
    bool any = false;
    for (int j = 0; j < kNu; ++j) {
      const bool e = InputStd(*pl.log, j) > kConstantInput;
      excited[j] = excited[j] || e;
      any = any || e;
    }
    if (!any) {
      warnings->push_back("log " + pl.name +
                          ": both inputs are constant (no excitation); it adds little information");
    }
  }
  if (!excited[0] && !excited[1]) {
    const InputKind kind = out.front().log->input;
    throw InputError(std::string("identify: no input excitation: ") + InputName(kind, 0) + " and " +
                     InputName(kind, 1) + " are constant in every log; "
                     "record an experiment with varying inputs (e.g. a prbs `excitation` experiment)");
  }
  static const std::array<std::vector<int>, kNu> kAffected = {
      std::vector<int>{kKfv, kKtv, kKtm, kBmr, kA7, kKg, kKum, kKfvNeg, kKtvNeg, kKtmNeg},
      std::vector<int>{kKfh, kKth, kKtt, kBtr, kA6, kKut, kKfhNeg, kKthNeg, kKttNeg}};
  for (int j = 0; j < kNu; ++j) {
    if (excited[j]) continue;
    std::vector<int> affected;
    for (int i : kAffected[j]) {
      if (spec.free[i]) affected.push_back(i);
    }
    warnings->push_back(std::string("input ") + InputName(out.front().log->input, j) +
                        " is constant in every log: poorly excited parameters: " +
                        (affected.empty() ? "none free" : JoinNames(affected)) +
                        " (see the identifiability analysis)");
  }
  SetNoiseLevels(o, &out, warnings);
  return out;
}

// Asymmetric propellers: a negative-speed coefficient is determined only by
// samples where its rotor turns backwards (the measured speed, else the
// guessed one). With (almost) none the logs cannot tell it from its positive
// partner: a warning naming them; the identifiability analysis then finds
// the null direction and reports them as not determined.
void WarnUnreversedRotors(const std::vector<PreparedLog>& logs, const Parameters& start,
                          const ParameterSpec& spec, std::vector<std::string>* warnings) {
  constexpr double kMinBackwardShare = 0.01;
  for (int r = 0; r < 2; ++r) {
    const int c = kOmegaM + r;
    std::vector<int> affected;
    for (int i = kKfvNeg; i < kNumParameters; ++i) {
      const int partner = PositivePartner(i);
      const bool main = partner == kKfv || partner == kKtv || partner == kKtm;
      if (main == (r == 0) && spec.free[i] && start.structure.IsActive(i)) affected.push_back(i);
    }
    if (affected.empty()) continue;
    long backward = 0, total = 0;
    for (const PreparedLog& pl : logs) {
      const Log& log = *pl.log;
      const std::vector<StateVector> guess =
          log.measured[c] ? std::vector<StateVector>() : GuessStates(log, start);
      for (size_t k = 0; k < log.size(); ++k) {
        const double w = log.measured[c] ? log.x[k](c) : guess[k](c);
        backward += w < 0 ? 1 : 0;
      }
      total += static_cast<long>(log.size());
    }
    const double share = total > 0 ? static_cast<double>(backward) / static_cast<double>(total) : 0;
    if (share >= kMinBackwardShare) continue;
    std::vector<int> partners;
    for (int i : affected) partners.push_back(PositivePartner(i));
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2g %%", 100 * share);
    warnings->push_back(JoinNames(affected) + " (the " + (r == 0 ? "main" : "tail") +
                        " rotor's negative-speed branch): " + StateName(c) + " < 0 in " +
                        std::to_string(backward) + " of " + std::to_string(total) +
                        " samples (" + buf + ") over the logs" +
                        (logs.size() > 0 && !logs.front().log->measured[c] ? " (guessed speeds)" : "") +
                        "; the logs cannot separate them from " + JoinNames(partners) +
                        ": not determined (fix them, drop the keys for a symmetric propeller, or "
                        "record an experiment that reverses the rotor)");
  }
}

// A voltage-input model without a torque in its logs (no d_v, d_h) and
// every torque-scale constant free: p -> lambda p of all of them leaves the
// motion unchanged, an exact null direction of the fit. A warning says how
// to set the scale.
void WarnFreeTorqueScale(const std::vector<PreparedLog>& logs, const Parameters& start,
                         const ParameterSpec& spec, std::vector<std::string>* warnings) {
  if (start.structure.input != InputKind::kVoltage) return;
  for (const PreparedLog& pl : logs) {
    if (pl.log->has_disturbance) return;  // a known torque sets the scale
  }
  for (int i = 0; i < kNumParameters; ++i) {
    if (IsTorqueScale(i) && start.structure.IsActive(i) && !spec.free[i]) return;
  }
  warnings->push_back(
      "voltage input: every torque constant (a1..a7, b1, b2, kfv..ktt, Bv..Btr, Cc, kum, kut) is "
      "free, and a voltage-input model's torques have no absolute scale (multiplying all of them by "
      "one factor leaves the motion unchanged): they are not determined; hold one known constant "
      "(b2, the default, from a static test, or a6, a7, or kum, kut) with `fix`");
}

// Where each parameter lives: slot[i] in the theta block (size entries), or
// -1 with its value in constant. The constant slots (fixed parameters of the
// full block, padding of the compact one) are held by a SubsetManifold.
struct ThetaLayout {
  int size = kNumParameters;
  std::array<int, kNumParameters> slot = IdentitySlots();
  std::vector<int> constant_slots;
  Parameters constant{};
};

ThetaLayout MakeLayout(const std::vector<int>& free, const Parameters& start) {
  ThetaLayout l;
  const int nf = static_cast<int>(free.size());
  l.constant = start;
  if (nf <= kMediumBlock) {
    l.size = nf <= kCompactBlock ? kCompactBlock : kMediumBlock;
    l.slot.fill(-1);
    for (int q = 0; q < nf; ++q) l.slot[free[q]] = q;
    for (int k = nf; k < l.size; ++k) l.constant_slots.push_back(k);
  } else {
    std::vector<bool> is_free(kNumParameters, false);
    for (int i : free) is_free[i] = true;
    for (int i = 0; i < kNumParameters; ++i) {
      if (!is_free[i]) l.constant_slots.push_back(i);
    }
  }
  return l;
}

SegmentData MakeSegment(const PreparedLog& pl, size_t j, const FitOptions& o,
                        const std::array<double, kNumParameters>& scale,
                        const std::array<bool, kNumParameters>& log_scale,
                        const ThetaLayout& layout) {
  SegmentData d;
  d.log = pl.log;
  d.k_begin = pl.bounds[j];
  d.k_end = pl.bounds[j + 1];
  const bool last = j + 1 == pl.NumSegments();
  d.measure_last = last;
  d.continuity = !last;
  for (int c = 0; c < kNx; ++c) {
    if (pl.channels[c]) {
      d.channels[d.num_channels++] = c;
      d.inv_sigma[c] = 1.0 / pl.sigma[c];
    }
    d.inv_sigma_continuity[c] = 1.0 / (o.continuity_sigma_ratio * pl.continuity_level[c]);
  }
  d.substeps = o.substeps;
  d.loss = o.loss;
  d.loss_scale = o.loss_scale;
  d.scale = scale;
  d.log_scale = log_scale;
  d.block_size = layout.size;
  d.slot = layout.slot;
  d.constant = layout.constant;
  return d;
}

struct Analysis {
  Eigen::MatrixXd F;  // reduced Gauss-Newton matrix of the free theta
  bool ridge = false;
};

// F = Hpp - Hxp^T Hxx^-1 Hxp from the Jacobian J = [J_p J_x] (CRS; columns:
// the free theta first, then the 6-blocks of the segment states in chain
// order). Every row touches at most two consecutive state blocks (a segment's
// start and the next segment's start), so Hxx = J_x^T J_x is block
// tridiagonal with 6x6 blocks D_k, O_k = H_{k,k+1}, and the states are
// eliminated by the block LDL^T recursion
//   S_0 = D_0,  S_k = D_k - O_{k-1}^T S_{k-1}^-1 O_{k-1},
//   Y_0 = B_0,  Y_k = B_k - O_{k-1}^T S_{k-1}^-1 Y_{k-1}     (B_k = H_{x_k, p}),
//   F = Hpp - sum_k Y_k^T S_k^-1 Y_k.
Analysis ReducedInformation(const ceres::CRSMatrix& crs, int num_free) {
  using Block = Eigen::Matrix<double, kNx, kNx>;
  const int nx = crs.num_cols - num_free;
  TRMS_DEMAND(nx % kNx == 0);
  const int nb = nx / kNx;
  Eigen::MatrixXd Hpp = Eigen::MatrixXd::Zero(num_free, num_free);
  std::vector<Block> D(nb, Block::Zero()), O(nb, Block::Zero());
  std::vector<Eigen::MatrixXd> B(nb, Eigen::MatrixXd::Zero(kNx, num_free));
  Eigen::VectorXd jp(num_free);
  for (int r = 0; r < crs.num_rows; ++r) {
    jp.setZero();
    int kb = -1;  // first state block of the row
    for (int e = crs.rows[r]; e < crs.rows[r + 1]; ++e) {
      const int c = crs.cols[e];
      if (c >= num_free) {
        const int k = (c - num_free) / kNx;
        kb = kb < 0 ? k : std::min(kb, k);
      }
    }
    Eigen::Matrix<double, 2 * kNx, 1> jx = Eigen::Matrix<double, 2 * kNx, 1>::Zero();
    for (int e = crs.rows[r]; e < crs.rows[r + 1]; ++e) {
      const int c = crs.cols[e];
      if (c < num_free) {
        jp(c) = crs.values[e];
        continue;
      }
      const int k = (c - num_free) / kNx;
      TRMS_DEMAND(k == kb || k == kb + 1);
      jx((k - kb) * kNx + (c - num_free) % kNx) = crs.values[e];
    }
    Hpp.selfadjointView<Eigen::Lower>().rankUpdate(jp);
    if (kb < 0) continue;
    const auto a = jx.head<kNx>();
    D[kb].noalias() += a * a.transpose();
    B[kb].noalias() += a * jp.transpose();
    if (kb + 1 < nb) {
      const auto b = jx.tail<kNx>();
      D[kb + 1].noalias() += b * b.transpose();
      B[kb + 1].noalias() += b * jp.transpose();
      O[kb].noalias() += a * b.transpose();
    }
  }
  Analysis out;
  Eigen::MatrixXd F = Hpp.selfadjointView<Eigen::Lower>();
  Eigen::MatrixXd Y_prev;
  Eigen::LDLT<Block> ldlt_prev;
  for (int k = 0; k < nb; ++k) {
    Block S = D[k];
    Eigen::MatrixXd Y = B[k];
    if (k > 0) {
      S.noalias() -= O[k - 1].transpose() * ldlt_prev.solve(O[k - 1]);
      Y.noalias() -= O[k - 1].transpose() * ldlt_prev.solve(Y_prev);
    }
    S = 0.5 * (S + S.transpose()).eval();
    Eigen::LDLT<Block> ldlt(S);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-12 * S.diagonal().maxCoeff())) {
      // A state the data do not determine (e.g. unobservable with the measured
      // channels): a relative ridge of 1e-12 profiles it out instead of
      // dividing by zero.
      S.diagonal().array() += 1e-12 * std::max(S.diagonal().maxCoeff(), 1e-300);
      ldlt.compute(S);
      out.ridge = true;
    }
    F.noalias() -= Y.transpose() * ldlt.solve(Y);
    ldlt_prev = ldlt;
    Y_prev = Y;
  }
  out.F = 0.5 * (F + F.transpose());
  return out;
}

// A residual block with a fixed Jacobian and zero residual. The covariance of
// a least-squares problem depends on its Jacobian only through
// J^T J = sum_b J_b^T J_b, and J_b^T J_b = R_b^T R_b for the R factor of the
// QR decomposition of a segment's Jacobian J_b (rows x (6 + n + 6)). The
// compressed problem (one R_b of at most 6 + n + 6 rows per segment instead of
// hundreds of sample rows) has the same covariance, and ceres::Covariance
// computes it an order of magnitude faster; it also makes DENSE_SVD
// affordable for rank-deficient problems.
class FixedJacobianCost final : public ceres::CostFunction {
 public:
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  explicit FixedJacobianCost(std::vector<RowMatrix> blocks) : blocks_(std::move(blocks)) {
    set_num_residuals(static_cast<int>(blocks_.front().rows()));
    for (const RowMatrix& b : blocks_) mutable_parameter_block_sizes()->push_back(static_cast<int>(b.cols()));
  }
  bool Evaluate(double const* const* /*parameters*/, double* residuals,
                double** jacobians) const override {
    std::fill(residuals, residuals + num_residuals(), 0.0);
    if (!jacobians) return true;
    for (size_t i = 0; i < blocks_.size(); ++i) {
      if (!jacobians[i]) continue;
      Eigen::Map<RowMatrix>(jacobians[i], blocks_[i].rows(), blocks_[i].cols()) = blocks_[i];
    }
    return true;
  }

 private:
  std::vector<RowMatrix> blocks_;
};

struct CompressedProblem {
  ceres::Problem problem;
  std::array<double, kNumParameters> theta{};  // the first layout.size entries
  std::vector<double> states;
  long rows = 0;
};

// Builds the compressed problem from the Jacobian at the optimum. Residual
// block b occupies rows [row_begin[b], row_begin[b + 1]) and touches state
// blocks first_state[b] (and first_state[b] + 1 when has_next[b]).
std::unique_ptr<CompressedProblem> CompressProblem(
    const ceres::CRSMatrix& J, const std::vector<int>& row_begin, const std::vector<int>& first_state,
    const std::vector<bool>& has_next, const std::vector<int>& free, const ThetaLayout& layout,
    const std::array<double, kNumParameters>& theta, int num_states) {
  using RowMatrix = FixedJacobianCost::RowMatrix;
  const int nf = static_cast<int>(free.size());
  auto out = std::make_unique<CompressedProblem>();
  out->theta = theta;
  out->states.assign(static_cast<size_t>(kNx) * num_states, 0.0);
  out->problem.AddParameterBlock(out->theta.data(), layout.size);
  if (!layout.constant_slots.empty()) {
    out->problem.SetManifold(out->theta.data(),
                             new ceres::SubsetManifold(layout.size, layout.constant_slots));
  }
  for (int k = 0; k < num_states; ++k) out->problem.AddParameterBlock(&out->states[kNx * k], kNx);
  const int ncols = kNx + nf + kNx;
  for (size_t b = 0; b + 1 < row_begin.size(); ++b) {
    const int r0 = row_begin[b], r1 = row_begin[b + 1];
    const int kb = first_state[b];
    Eigen::MatrixXd Jb = Eigen::MatrixXd::Zero(r1 - r0, ncols);
    for (int r = r0; r < r1; ++r) {
      for (int e = J.rows[r]; e < J.rows[r + 1]; ++e) {
        const int c = J.cols[e];
        int col;
        if (c < nf) {
          col = kNx + c;
        } else {
          const int k = (c - nf) / kNx;
          TRMS_DEMAND(k == kb || (has_next[b] && k == kb + 1));
          col = (k == kb ? 0 : kNx + nf) + (c - nf) % kNx;
        }
        Jb(r - r0, col) = J.values[e];
      }
    }
    const int p = std::min(r1 - r0, ncols);
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Jb);
    const Eigen::MatrixXd R =
        qr.matrixQR().topRows(p).triangularView<Eigen::Upper>().toDenseMatrix();
    RowMatrix Rs = R.leftCols(kNx);
    RowMatrix Rt = RowMatrix::Zero(p, layout.size);
    for (int q = 0; q < nf; ++q) Rt.col(layout.slot[free[q]]) = R.col(kNx + q);
    std::vector<RowMatrix> blocks = {Rs, Rt};
    std::vector<double*> params = {&out->states[kNx * kb], out->theta.data()};
    if (has_next[b]) {
      blocks.push_back(R.rightCols(kNx));
      params.push_back(&out->states[kNx * (kb + 1)]);
    }
    out->problem.AddResidualBlock(new FixedJacobianCost(std::move(blocks)), nullptr, params);
    out->rows += p;
  }
  return out;
}


// The least-squares problem of one fit: the prepared logs (with their segment
// states, Ceres parameter blocks), the theta block, and which residual block
// belongs to which log, segment and state blocks.
struct FitProblem {
  std::vector<PreparedLog> logs;
  ThetaLayout layout;
  std::array<double, kNumParameters> theta{};  // the first layout.size entries are the block
  std::vector<double> blocks;  // the logs' offsets and states (PreparedLog's spans); never resized
  long measurements = 0;
  std::unique_ptr<ceres::Problem> problem;
  std::shared_ptr<ceres::ParameterBlockOrdering> ordering;
  std::vector<double*> blocks_in_order;
  std::vector<ceres::ResidualBlockId> residual_ids;
  std::vector<int> residual_log, residual_segment;
  std::vector<int> residual_first_state;  // index of s_j among the state blocks
  std::vector<bool> residual_has_next;
  int num_states = 0;
  SpeedScaleBlock speed;  // rotor-speed scales (speed_scale_block.h)
};

double ToTheta(const FitResult& res, int i, double p) {
  return res.log_scale[i] ? std::log(p / res.scale[i]) : p / res.scale[i];
}

// Problem setup: checks the input (throws InputError), prepares the logs,
// chooses the scaling of every parameter, counts the degrees of freedom and
// guesses the segment states. Fills the input half of *res (start, spec,
// free, scale, log_scale, dof, warnings).
FitProblem SetUpFit(const std::vector<FitLog>& logs, const Parameters& start,
                    const ParameterSpec& spec, const FitOptions& o, FitResult* res) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("identify: " + why);
  res->start = start;
  res->estimate = start;
  res->spec = spec;
  const auto start_problems = ValidateParameters(start);
  if (!start_problems.empty()) throw InputError("starting parameters: " + start_problems.front());
  CheckStartInBounds(start, spec, "starting parameters");
  if (spec.free[kEpsF]) throw InputError("identify: eps_f is a model setting; it is never fitted");
  for (int i = kFirstStructural; i < kNumParameters; ++i) {
    if (!spec.free[i] || start.structure.IsActive(i)) continue;
    const bool gain = i == kKum || i == kKut;
    throw InputError(std::string("`free`: ") + ParameterTable()[i].name + " is not a parameter of " +
                     "this model: " +
                     (gain ? "the actuator gains kum, kut belong to an `input: voltage` model"
                           : std::string("the starting parameters have no ") +
                                 ParameterTable()[i].name +
                                 " key (symmetric propellers); add it to the parameter file"));
  }
  for (const FitLog& l : logs) {
    if (l.log != nullptr) CheckLogInput(*l.log, start, "the starting parameter file");
  }
  res->free = spec.FreeIndices();
  const int nf = static_cast<int>(res->free.size());
  if (nf == 0) throw InputError("`free`: no free parameter (check `free` / `fix`)");

  FitProblem fp;
  fp.logs = PrepareLogs(logs, spec, o, &res->warnings);
  WarnUnreversedRotors(fp.logs, start, spec, &res->warnings);
  WarnFreeTorqueScale(fp.logs, start, spec, &res->warnings);

  // Scaling: p = scale exp(theta) (positive domain, positive start) or
  // p = scale theta (signed or starting at 0); theta = 0 resp. +-1 at the start.
  fp.layout = MakeLayout(res->free, start);
  for (int i = 0; i < kNumParameters; ++i) {
    const double nominal = ParameterTable()[i].nominal;
    res->log_scale[i] = spec.lower[i] >= 0 && start[i] > 0;
    res->scale[i] = res->log_scale[i]         ? start[i]
                    : std::abs(start[i]) > 0  ? std::abs(start[i])
                    : std::abs(nominal) > 0   ? std::abs(nominal)
                                              : 1.0;
    if (fp.layout.slot[i] >= 0) {
      fp.theta[fp.layout.slot[i]] = res->log_scale[i] ? 0.0 : start[i] / res->scale[i];
    }
  }

  // Counting: residuals and degrees of freedom.
  for (const PreparedLog& pl : fp.logs) {
    int nch = 0;
    for (int c = 0; c < kNx; ++c) nch += pl.channels[c] ? 1 : 0;
    fp.measurements += static_cast<long>(pl.log->size()) * nch;
  }
  long num_offsets = 0;
  for (const PreparedLog& pl : fp.logs) num_offsets += static_cast<long>(pl.offset_channels.size());
  res->dof = fp.measurements - nf - num_offsets - kNx * static_cast<long>(fp.logs.size());
  if (res->dof <= 0) {
    throw InputError("identify: " + std::to_string(fp.measurements) + " measurements for " +
                     std::to_string(nf) + " parameters and " +
                     std::to_string(kNx * fp.logs.size()) + " initial states and " +
                     std::to_string(num_offsets) +
                     " offsets: too little data (give longer logs or fix parameters)");
  }

  // Every log's offsets (starting at 0) and segment states in one buffer, in
  // log order. Ceres orders the parameter blocks of an elimination group by
  // their address, and the linear solver's sums follow that order: with a
  // buffer per log, the heap's layout -- which changes from run to run -- made
  // the same fit differ in the last digits (measured: the walkthrough's
  // estimates ~1e-10 apart between runs on 1 thread).
  size_t total = 0;
  for (const PreparedLog& pl : fp.logs) total += pl.offset_channels.size() + kNx * pl.NumSegments();
  fp.blocks.assign(total, 0.0);
  double* next = fp.blocks.data();
  for (PreparedLog& pl : fp.logs) {
    pl.offsets = {next, pl.offset_channels.size()};
    next += pl.offsets.size();
    pl.states = {next, kNx * pl.NumSegments()};
    next += pl.states.size();
  }
  // The starting segment states.
  for (PreparedLog& pl : fp.logs) {
    const std::vector<StateVector> guess = GuessStates(*pl.log, start);
    for (size_t j = 0; j < pl.NumSegments(); ++j) {
      for (int i = 0; i < kNx; ++i) pl.State(j)[i] = guess[pl.bounds[j]](i);
    }
  }
  return fp;
}

// (Re)builds the Ceres problem of *fp for one stage's loss (a robust fit is
// solved twice, see SolveFit), from the current theta and segment states.
void BuildProblem(const ParameterSpec& spec, const FitOptions& stage, const FitResult& res,
                  FitProblem* fp) {
  fp->problem = std::make_unique<ceres::Problem>();
  ceres::Problem& problem = *fp->problem;
  const ThetaLayout& layout = fp->layout;
  double* theta = fp->theta.data();
  problem.AddParameterBlock(theta, layout.size);
  std::vector<int> constant_slots = layout.constant_slots;
  for (int i : stage.first_stage_hold) {
    if (layout.slot[i] >= 0) constant_slots.push_back(layout.slot[i]);
  }
  if (!constant_slots.empty()) {
    problem.SetManifold(theta, new ceres::SubsetManifold(layout.size, constant_slots));
  }
  for (int i : res.free) {
    const int k = layout.slot[i];
    double lo = spec.lower[i];
    if (res.log_scale[i]) {
      // exp(theta) > 0 keeps the domain's bound 0 by construction; the floor
      // 1e-12 x start keeps exp from underflowing to 0 (the analysis divides
      // by p) for a parameter the data push towards 0.
      problem.SetParameterLowerBound(theta, k,
                                     std::max(lo > 0 ? ToTheta(res, i, lo) : -kInf, std::log(1e-12)));
    } else {
      if (spec.lower_open[i]) lo += 1e-6 * res.scale[i];
      if (std::isfinite(lo)) problem.SetParameterLowerBound(theta, k, ToTheta(res, i, lo));
    }
    if (std::isfinite(spec.upper[i])) {
      problem.SetParameterUpperBound(theta, k, ToTheta(res, i, spec.upper[i]));
    }
  }
  fp->ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  fp->ordering->AddElementToGroup(theta, 1);
  fp->blocks_in_order = {theta};
  fp->residual_ids.clear();
  fp->residual_log.clear();
  fp->residual_segment.clear();
  fp->residual_first_state.clear();
  fp->residual_has_next.clear();
  fp->num_states = 0;
  // The encoder offsets (offsets.h) come right after theta in the Jacobian's
  // columns: the analysis treats them as parameters.
  for (PreparedLog& pl : fp->logs) {
    if (pl.offsets.empty()) continue;
    problem.AddParameterBlock(pl.offsets.data(), static_cast<int>(pl.offsets.size()));
    fp->ordering->AddElementToGroup(pl.offsets.data(), 1);
    fp->blocks_in_order.push_back(pl.offsets.data());
  }
  // The speed scales (speed_scale.h) after the offsets.
  if (!fp->speed.empty()) {
    problem.AddParameterBlock(fp->speed.theta.data(), static_cast<int>(fp->speed.channels.size()));
    fp->ordering->AddElementToGroup(fp->speed.theta.data(), 1);
    fp->blocks_in_order.push_back(fp->speed.theta.data());
  }
  for (size_t l = 0; l < fp->logs.size(); ++l) {
    PreparedLog& pl = fp->logs[l];
    const int first_state_of_log = fp->num_states;
    fp->num_states += static_cast<int>(pl.NumSegments());
    for (size_t j = 0; j < pl.NumSegments(); ++j) {
      problem.AddParameterBlock(pl.State(j), kNx);
      fp->ordering->AddElementToGroup(pl.State(j), j % 2 == 0 ? 0 : 1);
      fp->blocks_in_order.push_back(pl.State(j));
    }
    for (size_t j = 0; j < pl.NumSegments(); ++j) {
      const SegmentData data = MakeSegment(pl, j, stage, res.scale, res.log_scale, layout);
      std::vector<double*> blocks = {pl.State(j), theta};
      if (data.continuity) blocks.push_back(pl.State(j + 1));
      ceres::CostFunction* cost = nullptr;
      const bool scaled = fp->speed.Scales(pl.channels);
      SegmentData inner = data;
      if (scaled) inner.loss = LossType::kNone;  // SpeedScaleSegmentCost applies it
      if (pl.offsets.empty()) {
        cost = new ShootingSegmentCost(inner);
      } else {
        cost = new OffsetSegmentCost(inner, pl.offset_channels);
        blocks.push_back(pl.offsets.data());
      }
      if (scaled) {
        cost = fp->speed.Wrap(cost, data);
        blocks.push_back(fp->speed.theta.data());
      }
      fp->residual_ids.push_back(problem.AddResidualBlock(cost, nullptr, blocks));
      fp->residual_log.push_back(static_cast<int>(l));
      fp->residual_segment.push_back(static_cast<int>(j));
      fp->residual_first_state.push_back(first_state_of_log + static_cast<int>(j));
      fp->residual_has_next.push_back(data.continuity);
    }
  }
}

ceres::Solver::Options SolverOptions(const FitOptions& o) {
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  switch (o.linear_solver) {
    case LinearSolver::kSparseSchur: so.linear_solver_type = ceres::SPARSE_SCHUR; break;
    case LinearSolver::kDenseSchur: so.linear_solver_type = ceres::DENSE_SCHUR; break;
    case LinearSolver::kIterativeSchur:
      so.linear_solver_type = ceres::ITERATIVE_SCHUR;
      so.preconditioner_type = ceres::SCHUR_JACOBI;
      // The continuity weights make the reduced system stiff: inexact steps
      // at Ceres' default forcing (eta = 0.1) stall far from the optimum.
      so.eta = 1e-6;
      so.max_linear_solver_iterations = 2000;
      break;
    case LinearSolver::kSparseNormalCholesky:
      so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
      break;
  }
  so.sparse_linear_algebra_library_type = SparseLibrary();
  so.num_threads = o.num_threads;
  so.function_tolerance = o.function_tolerance;
  so.parameter_tolerance = o.parameter_tolerance;
  so.gradient_tolerance = o.gradient_tolerance;
  // With bounds, Ceres follows each trust-region step by a projected Armijo
  // line search; its default cubic interpolation evaluates the Jacobian at the
  // trial point (a second Jacobian per iteration). Bisection needs only costs.
  so.line_search_interpolation_type = ceres::BISECTION;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  return so;
}

// Solve: Levenberg-Marquardt in one or more stages (a robust loss, a
// continuation). Fills res->solver; returns the last stage's summary.
ceres::Solver::Summary SolveFit(const ParameterSpec& spec, const FitOptions& o, FitProblem* fp,
                                FitResult* res) {
  ceres::Solver::Options so = SolverOptions(o);
  // A robust loss flattens the cost of the large residuals of a poor start,
  // where the iterations then stall: the first stage fits by least squares,
  // the second with the loss from there.
  // With FitOptions::first_stage_hold, a least-squares stage with those held
  // comes first; the later stages free them. With loose_continuity_ratio, the
  // least-squares stages before the last weight the continuity loosely,
  // sqrt(10) tighter each until the last stage's continuity_sigma_ratio (one
  // step from 1 to 0.01 took 152 iterations on the angles-only logs of
  // docs/identify.md, steps of sqrt(10) 6-18 each).
  std::vector<FitOptions> stages;
  bool any_held = false;
  for (int i : o.first_stage_hold) any_held = any_held || fp->layout.slot[i] >= 0;
  const bool loose = o.loose_continuity_ratio > 0;
  FitOptions least_squares = o;
  least_squares.loss = LossType::kNone;
  if (loose) least_squares.continuity_sigma_ratio = o.loose_continuity_ratio;
  if (any_held) stages.push_back(least_squares);
  least_squares.first_stage_hold.clear();
  for (double r = o.loose_continuity_ratio; loose && r > 1.5 * o.continuity_sigma_ratio; r /= std::sqrt(10.0)) {
    least_squares.continuity_sigma_ratio = r;
    stages.push_back(least_squares);
  }
  FitOptions last = o;
  last.first_stage_hold.clear();

  if (o.loss != LossType::kNone) {
    stages.push_back(last);
    stages.back().loss = LossType::kNone;
  }
  stages.push_back(last);
  ceres::Solver::Summary summary;
  bool stopped_statistically = false;
  int iterations = 0;
  double initial_cost = 0, seconds = 0;
  for (size_t k = 0; k < stages.size(); ++k) {
    BuildProblem(spec, stages[k], *res, fp);
    so.linear_solver_ordering = fp->ordering;
    so.max_num_iterations = o.max_iterations;  // per stage
    FitCallback callback(o.progress, o.stagnation_cost_change, o.stagnation_iterations,
                         0.05 * static_cast<double>(fp->measurements));
    so.callbacks = {&callback};
    ceres::Solve(so, fp->problem.get(), &summary);
    so.callbacks.clear();
    // (Ceres leaves the counts at -1 and the costs at -1 when the problem
    // failed before its first evaluation.)
    iterations += std::max(0, summary.num_successful_steps) + std::max(0, summary.num_unsuccessful_steps);
    seconds += summary.total_time_in_seconds;
    if (k == 0) initial_cost = summary.initial_cost >= 0 ? summary.initial_cost : kNaN;
    stopped_statistically = callback.stopped();
    const bool converged = summary.termination_type == ceres::CONVERGENCE ||
                           summary.termination_type == ceres::USER_SUCCESS;
    // A preparatory stage that ran out of iterations still hands its states
    // on: what the next stage frees or tightens may be what it lacked.
    const bool preparatory = k + 1 < stages.size() &&
                             summary.termination_type == ceres::NO_CONVERGENCE;
    if (!converged && !preparatory) break;
  }

  res->solver.iterations = iterations;
  res->solver.termination = ceres::TerminationTypeToString(summary.termination_type);
  res->solver.message = stopped_statistically
                            ? "statistically converged: the cost fell by less than " +
                                  Fmt(o.stagnation_cost_change) + " in " +
                                  std::to_string(o.stagnation_iterations) +
                                  " successive iterations at the noise level"
                            : summary.message;
  res->solver.seconds = seconds;
  res->solver.initial_cost = initial_cost;
  res->solver.final_cost = summary.final_cost >= 0 ? summary.final_cost : kNaN;
  res->solver.num_residuals = summary.num_residuals;
  res->solver.num_parameter_blocks = summary.num_parameter_blocks;
  res->solver.num_parameters = summary.num_effective_parameters;
  res->solver.linear_solver = ceres::LinearSolverTypeToString(summary.linear_solver_type_used);
  return summary;
}

// The estimate and every log's segment states from the solved problem.
void CollectEstimate(const ParameterSpec& spec, FitProblem* fp, FitResult* res) {
  for (int i = 0; i < kNumParameters; ++i) {
    const double t = fp->layout.slot[i] >= 0 ? fp->theta[fp->layout.slot[i]] : 0.0;
    res->estimate[i] = !spec.free[i]       ? res->start[i]  // exactly, not scale * (start / scale)
                       : res->log_scale[i] ? res->scale[i] * std::exp(t)
                                           : res->scale[i] * t;
  }
  for (PreparedLog& pl : fp->logs) {
    LogEstimate le;
    le.name = pl.name;
    le.channels = pl.channels;
    le.sigma = pl.sigma;
    le.sigma_estimated = pl.estimated;
    le.segment_starts.assign(pl.bounds.begin(), pl.bounds.end() - 1);
    for (size_t j = 0; j < pl.NumSegments(); ++j) {
      StateVector s;
      for (int i = 0; i < kNx; ++i) s(i) = pl.State(j)[i];
      le.segment_states.push_back(s);
    }
    le.x0 = le.segment_states.front();
    for (size_t q = 0; q < pl.offset_channels.size(); ++q) {
      le.offset_fitted[pl.offset_channels[q]] = true;
      le.offset[pl.offset_channels[q]] = pl.offsets[q];
      le.offset_std_error[pl.offset_channels[q]] = kNaN;
    }
    res->logs.push_back(le);
  }
  fp->speed.Collect(res);
}

// The status from the solver's termination and the estimate's domain; false
// when the fit ends there (no analysis of a failed fit).
bool SetSolverStatus(const ceres::Solver::Summary& summary, const FitOptions& o, FitResult* res) {
  switch (summary.termination_type) {
    case ceres::CONVERGENCE:
    case ceres::USER_SUCCESS:
      res->status = FitStatus::kConverged;
      break;
    case ceres::NO_CONVERGENCE:
      res->status = FitStatus::kIterationLimit;
      res->message = "the fit reached the iteration limit (" + std::to_string(o.max_iterations) +
                     ") before converging: raise `max_iterations`, or start closer (" +
                     summary.message + ")";
      break;  // analysed below, to tell whether it crept along a flat direction
    default:
      res->status = FitStatus::kFailed;
      res->message = "the fit failed: " + summary.message;
      if (summary.iterations.size() <= 1) {
        res->message += " (the model could not be integrated along the logs from the start: the "
                        "starting parameters or states leave the model's domain)";
      }
      return false;
  }
  const auto problems = ValidateParameters(res->estimate);
  if (!problems.empty()) {
    if (res->ok()) {
      res->status = FitStatus::kFailed;
      res->message = "the fitted parameters leave the physical domain: " + problems.front();
    }
    return false;
  }
  return true;
}

// Residual statistics per log: RMS per channel (in the channel's unit) and the
// largest continuity defect.
void ResidualStatistics(const FitProblem& fp, const std::vector<double>& residuals,
                        const FitOptions& o, FitResult* res) {
  std::vector<std::array<double, kNx>> sum2(fp.logs.size());
  std::vector<std::array<long, kNx>> count(fp.logs.size());
  for (auto& a : sum2) a.fill(0);
  for (auto& a : count) a.fill(0);
  size_t row = 0;
  for (size_t b = 0; b < fp.residual_ids.size(); ++b) {
    const int l = fp.residual_log[b];
    const PreparedLog& pl = fp.logs[l];
    const SegmentData d =
        MakeSegment(pl, fp.residual_segment[b], o, res->scale, res->log_scale, fp.layout);
    for (int k = 0; k < d.NumMeasurementSamples(); ++k) {
      for (int c = 0; c < d.num_channels; ++c) {
        const int ch = d.channels[c];
        // A scaled channel's residual (x / q - y') / sigma' in rad/s at the fitted scale.
        const double r = residuals[row++] * pl.sigma[ch] * fp.speed.Factor(ch);
        sum2[l][ch] += r * r;
        ++count[l][ch];
      }
    }
    if (d.continuity) {
      for (int i = 0; i < kNx; ++i) {
        const double defect = std::abs(residuals[row++]) * o.continuity_sigma_ratio;
        res->logs[l].max_continuity_defect = std::max(res->logs[l].max_continuity_defect, defect);
      }
    }
  }
  for (size_t l = 0; l < fp.logs.size(); ++l) {
    for (int c = 0; c < kNx; ++c) {
      res->logs[l].residual_rms[c] =
          count[l][c] ? std::sqrt(sum2[l][c] / static_cast<double>(count[l][c])) : 0.0;
    }
  }
}

// The per-sample output errors y - y_hat of every log on its fitted segments,
// without the robust loss (each segment's functor evaluated in double).
void SampleResiduals(const FitProblem& fp, const FitOptions& o, FitResult* res) {
  for (size_t l = 0; l < fp.logs.size(); ++l) {
    res->logs[l].residuals.assign(fp.logs[l].log->size(), StateVector::Zero());
  }
  std::vector<double> r;
  for (size_t b = 0; b < fp.residual_ids.size(); ++b) {
    const int l = fp.residual_log[b];
    const PreparedLog& pl = fp.logs[l];
    const size_t j = static_cast<size_t>(fp.residual_segment[b]);
    SegmentData d = MakeSegment(pl, j, o, res->scale, res->log_scale, fp.layout);
    d.loss = LossType::kNone;
    r.assign(static_cast<size_t>(d.NumResiduals()), 0.0);
    const SegmentFunctor f(d);
    std::vector<double> state(pl.states.begin() + static_cast<long>(kNx * j),
                              pl.states.begin() + static_cast<long>(kNx * (j + 1)));
    if (fp.speed.Scales(pl.channels)) fp.speed.ToModelUnits(state.data());  // x~ -> rad/s
    if (!f(state.data(), fp.theta.data(), r.data())) continue;
    size_t row = 0;
    for (int k = 0; k < d.NumMeasurementSamples(); ++k) {
      for (int c = 0; c < d.num_channels; ++c) {
        const int ch = d.channels[c];
        // r = (x - y) / sigma; with an offset o the model's output is x + o.
        // With a speed scale the model's output is x / q in y' units: q y' - x in rad/s.
        const size_t ks = d.k_begin + static_cast<size_t>(k);
        res->logs[l].residuals[ks](ch) = -r[row++] * pl.sigma[ch] - res->logs[l].offset[ch] +
                                         (fp.speed.Factor(ch) - 1) * pl.log->x[ks](ch);
      }
    }
  }
}

// What the identifiability analysis found: the flagged parameters and the
// singular value below which a direction is null.
struct Identifiability {
  std::set<int> flagged;
  double s_null = 0;
  OffsetInformation offsets;  // with encoder offsets (offsets.h)
};

// Identifiability: eigen-decomposition of the reduced information matrix.
// The analysis's units a_i (fit.h "Uncertainty"): |estimate| for a
// log-scaled parameter that did not collapse below kCollapsedFraction x its
// start; the fit's scale (start or |nominal|) otherwise.
void SetAnalysisScales(FitResult* res) {
  for (int i = 0; i < kNumParameters; ++i) {
    const double e = std::abs(res->estimate[i]);
    const bool relative = res->log_scale[i] && e >= kCollapsedFraction * res->scale[i];
    res->analysis_scale[i] = relative ? e : res->scale[i];
  }
}

// The analysis works in the linear relative coordinates u_i = p_i / a_i
// of every parameter, whatever the fit's own coordinates: dr/du =
// (dr/dtheta) a_i / p_i for a log-scaled parameter (p = scale exp(theta)),
// (dr/dtheta) a_i / scale_i for a linear one (exact, no cancellation).
// Rescales *jac's parameter columns to u; fills the analysis scales, the
// singular values and vectors, null directions, relative standard errors
// and the unidentifiable parameters of *res.
Identifiability AnalyseIdentifiability(ceres::CRSMatrix* jac, const FitOptions& o,
                                       int num_offsets, FitResult* res) {
  const int nf = static_cast<int>(res->free.size());
  const double s = std::sqrt(res->residual_variance);
  SetAnalysisScales(res);
  for (int e = 0; e < static_cast<int>(jac->values.size()); ++e) {
    const int c = jac->cols[e];
    if (c >= nf) continue;
    const int i = res->free[c];
    jac->values[e] *= res->analysis_scale[i] / (res->log_scale[i] ? res->estimate[i] : res->scale[i]);
  }
  Analysis analysis = ReducedInformation(*jac, nf + num_offsets);
  Identifiability id;
  if (num_offsets > 0) {
    // The offsets' standard errors, and the parameters' information with the
    // offsets profiled out (offsets.h).
    id.offsets = ProfileOffsets(analysis.F, nf, s, o.rank_tolerance, o.identifiability_threshold);
    analysis.F = id.offsets.parameter_information;
  }
  if (analysis.ridge) {
    res->warnings.push_back("some segment states are not determined by the data (the reduced "
                            "information needed a ridge); check the measured channels");
  }
  const SymmetricEigen eig = SymmetricEigenDecomposition(analysis.F);
  // Descending order.
  res->singular_values.resize(nf);
  res->singular_vectors.resize(nf, nf);
  for (int k = 0; k < nf; ++k) {
    const int src = nf - 1 - k;
    res->singular_values(k) = std::sqrt(std::max(eig.values(src), 0.0));
    res->singular_vectors.col(k) = eig.vectors.col(src);
  }
  const double smax = res->singular_values(0);
  id.s_null = o.rank_tolerance * smax;
  std::set<int> suggested;
  for (int k = nf - 1; k >= 0; --k) {  // weakest direction first
    const double sv = res->singular_values(k);
    const double rel = sv > id.s_null ? s / sv : kInf;
    if (!(sv <= id.s_null || rel > o.identifiability_threshold)) continue;
    NullDirection nd;
    nd.singular_value = sv;
    nd.relative_std = rel;
    const Eigen::VectorXd v = res->singular_vectors.col(k);
    const double vmax = v.cwiseAbs().maxCoeff();
    std::vector<int> order(nf);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return std::abs(v(a)) > std::abs(v(b)); });
    for (int q : order) {
      if (std::abs(v(q)) < 0.5 * vmax) break;
      nd.dominant.emplace_back(res->free[q], v(q));
      id.flagged.insert(res->free[q]);
      if (nd.suggest_fix < 0 && !suggested.count(res->free[q])) nd.suggest_fix = res->free[q];
    }
    if (nd.suggest_fix < 0) nd.suggest_fix = nd.dominant.front().first;
    suggested.insert(nd.suggest_fix);
    res->null_directions.push_back(nd);
  }
  res->relative_std_error.assign(nf, 0.0);
  for (int q = 0; q < nf; ++q) {
    double acc = 0;
    for (int k = 0; k < nf; ++k) {
      const double sv = res->singular_values(k);
      const double vq = res->singular_vectors(q, k);
      if (sv > id.s_null) {
        acc += vq * vq / (sv * sv);
      } else if (std::abs(vq) > 1e-6) {
        acc = kInf;
        break;
      }
    }
    res->relative_std_error[q] = s * std::sqrt(acc);
    if (!(res->relative_std_error[q] <= o.identifiability_threshold)) id.flagged.insert(res->free[q]);
  }
  res->unidentifiable.assign(id.flagged.begin(), id.flagged.end());
  if (!res->unidentifiable.empty()) {
    res->warnings.push_back("not determined by these logs: " + JoinNames(res->unidentifiable) +
                            " (no confident estimate; fix them or record more exciting logs; "
                            "`auto_fix` fixes the suggested ones)");
  }
  return id;
}

// A fit stopped by the iteration limit: names the near-null directions at the
// last iterate in the message (they are what the iterations crept along).
void ExplainIterationLimit(FitResult* res) {
  if (res->null_directions.empty()) return;
  std::vector<int> dominant;
  for (const NullDirection& nd : res->null_directions) {
    for (const auto& [i, v] : nd.dominant) dominant.push_back(i);
  }
  std::sort(dominant.begin(), dominant.end());
  dominant.erase(std::unique(dominant.begin(), dominant.end()), dominant.end());
  res->message += "; at the last iterate the data do not determine " + JoinNames(dominant) +
                  " (near-null directions): fix them (`fix`, or `auto_fix`)";
}

// The free parameters that ended on (within 1e-6 scale of) a bound.
void FindBoundsReached(const ParameterSpec& spec, FitResult* res) {
  for (int i : res->free) {
    double lo = spec.lower[i];
    if (spec.lower_open[i] && !res->log_scale[i]) lo += 1e-6 * res->scale[i];
    // (a log-scaled parameter never reaches 0, it tends to it: within
    // 1e-6 scale of the bound counts as on it)
    const double tol = 1e-6 * res->scale[i];
    if (res->estimate[i] <= lo + tol || res->estimate[i] >= spec.upper[i] - tol) {
      res->at_bound.push_back(i);
    }
  }
  if (!res->at_bound.empty()) {
    res->warnings.push_back("ended on a bound: " + JoinNames(res->at_bound) +
                            " (their standard errors assume an interior optimum)");
  }
}

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Covariance of theta (layout.size square, unscaled by s^2) by
// ceres::Covariance on the compressed problem: SPARSE_QR, else a dense SVD
// (pseudo-inverse) when affordable, else SPARSE_QR conditional on the
// unidentifiable parameters. Fills res->covariance_info.
RowMajorMatrix ThetaCovariance(const FitProblem& fp, const ceres::CRSMatrix& jac,
                               const Identifiability& id, const FitOptions& o, FitResult* res) {
  const ThetaLayout& layout = fp.layout;
  const int nf = static_cast<int>(res->free.size());
  RowMajorMatrix C = Eigen::MatrixXd::Zero(layout.size, layout.size);
  std::vector<int> row_begin = {0};
  for (size_t b = 0; b < fp.residual_ids.size(); ++b) {
    row_begin.push_back(row_begin.back() +
                        fp.problem->GetCostFunctionForResidualBlock(fp.residual_ids[b])->num_residuals());
  }
  TRMS_DEMAND(row_begin.back() == jac.num_rows);
  const std::unique_ptr<CompressedProblem> compressed =
      CompressProblem(jac, row_begin, fp.residual_first_state, fp.residual_has_next, res->free,
                      layout, fp.theta, fp.num_states);
  auto compute = [&](ceres::CovarianceAlgorithmType algo) {
    ceres::Covariance::Options co;
    co.algorithm_type = algo;
    co.num_threads = o.num_threads;
    co.apply_loss_function = true;
    co.sparse_linear_algebra_library_type = SparseLibrary();
    if (algo == ceres::DENSE_SVD) {
      co.null_space_rank = -1;
      co.min_reciprocal_condition_number = 1e-14;
    }
    ceres::Covariance cov(co);
    const double* t = compressed->theta.data();
    const std::vector<std::pair<const double*, const double*>> blocks = {{t, t}};
    if (!cov.Compute(blocks, &compressed->problem)) return false;
    return cov.GetCovarianceBlock(t, t, C.data());
  };
  const double jac_rows = static_cast<double>(compressed->rows);
  const double jac_cols = static_cast<double>(jac.num_cols);
  constexpr double kDenseSvdFlops = 2e10;  // m n^2 above which a dense SVD is too slow
  // An exact null direction (found by the analysis) makes SPARSE_QR fail: skip it.
  const bool rank_deficient = res->singular_values(nf - 1) <= id.s_null;
  if (!rank_deficient && compute(ceres::SPARSE_QR)) {
    res->covariance_info = {true, "SPARSE_QR", {}, ""};
  } else if (jac_rows * jac_cols * jac_cols <= kDenseSvdFlops && compute(ceres::DENSE_SVD)) {
    res->covariance_info = {true, "DENSE_SVD", {}, "the Jacobian is rank deficient: pseudo-inverse"};
  } else {
    std::vector<int> held = layout.constant_slots;
    std::vector<int> unflagged_free;
    for (int i : res->free) {
      if (id.flagged.count(i)) held.push_back(layout.slot[i]);
      else unflagged_free.push_back(i);
    }
    std::sort(held.begin(), held.end());
    if (!unflagged_free.empty()) {
      compressed->problem.SetManifold(compressed->theta.data(),
                                      new ceres::SubsetManifold(layout.size, held));
      if (compute(ceres::SPARSE_QR)) {
        res->covariance_info = {true, "SPARSE_QR", res->unidentifiable,
                                "conditional on the unidentifiable parameters"};
      }
    }
    if (!res->covariance_info.ok) {
      res->covariance_info.message = "the covariance could not be computed (rank-deficient Jacobian)";
      res->warnings.push_back("no covariance: " + res->covariance_info.message);
    }
  }
  return C;
}

// With encoder offsets: the covariance of u as the pseudo-inverse of the
// reduced information (states and offsets profiled out; the directions the
// analysis found null dropped), in the layout's slots.
RowMajorMatrix ReducedInformationCovariance(const ThetaLayout& layout, const Identifiability& id,
                                            FitResult* res) {
  const int nf = static_cast<int>(res->free.size());
  const Eigen::MatrixXd Cu =
      PseudoInverseFromSpectrum(res->singular_values, res->singular_vectors, id.s_null);
  RowMajorMatrix C = Eigen::MatrixXd::Zero(layout.size, layout.size);
  for (int a = 0; a < nf; ++a) {
    for (int b = 0; b < nf; ++b) C(layout.slot[res->free[a]], layout.slot[res->free[b]]) = Cu(a, b);
  }
  res->covariance_info = {true, "REDUCED_INFORMATION", {},
                          "with encoder offsets: pseudo-inverse of the reduced information "
                          "(segment states and offsets profiled out)"};
  return C;
}

// The offsets' standard errors (id.offsets, in the order of the logs and
// their offset channels) into the per-log estimates.
void StoreOffsetErrors(const FitProblem& fp, const Identifiability& id, FitResult* res) {
  size_t q = 0;
  std::vector<std::string> undetermined;
  for (size_t l = 0; l < fp.logs.size(); ++l) {
    for (int c : fp.logs[l].offset_channels) {
      TRMS_DEMAND(q < id.offsets.std_error.size());
      res->logs[l].offset_std_error[c] = id.offsets.std_error[q];
      res->logs[l].offset_determined[c] = id.offsets.determined[q];
      if (!id.offsets.determined[q]) undetermined.push_back(fp.logs[l].name + ":" + StateName(c));
      ++q;
    }
  }
  if (!undetermined.empty()) res->warnings.push_back(UndeterminedOffsetsWarning(undetermined));
  fp.speed.StoreErrors(id.offsets, q, res);  // the speed scales follow the offsets
}

// Covariance, standard errors and correlation of the parameters from the
// covariance C of u: cov(p) = s^2 A C A, A = diag(analysis_scale); undefined
// (NaN) for the flagged parameters.
void ParameterCovariance(const RowMajorMatrix& C, const ThetaLayout& layout,
                         const Identifiability& id, FitResult* res) {
  const int nf = static_cast<int>(res->free.size());
  res->covariance = Eigen::MatrixXd::Constant(nf, nf, kNaN);
  res->correlation = Eigen::MatrixXd::Constant(nf, nf, kNaN);
  res->std_error.assign(nf, kNaN);
  if (!res->covariance_info.ok) return;
  for (int a = 0; a < nf; ++a) {
    for (int b = 0; b < nf; ++b) {
      const int i = res->free[a], j = res->free[b];
      if (id.flagged.count(i) || id.flagged.count(j)) continue;
      res->covariance(a, b) = res->residual_variance * C(layout.slot[i], layout.slot[j]) *
                              res->analysis_scale[i] * res->analysis_scale[j];
    }
  }
  for (int a = 0; a < nf; ++a) {
    const double v = res->covariance(a, a);
    if (std::isfinite(v) && v >= 0) res->std_error[a] = std::sqrt(v);
  }
  for (int a = 0; a < nf; ++a) {
    for (int b = 0; b < nf; ++b) {
      const double den = res->std_error[a] * res->std_error[b];
      if (std::isfinite(den) && den > 0) res->correlation(a, b) = res->covariance(a, b) / den;
    }
  }
}

// The final verdict on the residual level: a failure at 10 times the noise, a
// warning at 5 times.
void AssessResidualLevel(FitResult* res) {
  const double s = std::sqrt(res->residual_variance);
  if (res->residual_variance > kFailedResidualVariance) {
    // Residuals 10 times the noise: not a fit of these logs' dynamics.
    res->status = FitStatus::kFailed;
    res->message = "the fit ended with residuals " + Fmt(s) +
                   " times the noise levels: a local minimum that does not follow the logs "
                   "(try a shorter `segment_seconds` or a closer start) or far too small `noise_sigma` levels";
    return;
  }
  if (res->residual_variance > 25) {
    res->warnings.push_back("the weighted residuals are " + Fmt(s) +
                            " times the noise levels: the model does not explain the logs (or the "
                            "`noise_sigma` levels are too small)");
  }
}

// Replaces the guessed segment states and zero offsets of the logs that
// `warm` fitted with the same segments (FitParameters' warm-start overload).
void WarmStart(const std::vector<LogEstimate>& warm, FitProblem* fp) {
  for (PreparedLog& pl : fp->logs) {
    const LogEstimate* w = nullptr;
    for (const LogEstimate& le : warm) {
      if (le.name == pl.name) w = &le;
    }
    if (!w || w->segment_states.size() != pl.NumSegments() ||
        w->segment_starts.size() != pl.NumSegments() ||
        !std::equal(w->segment_starts.begin(), w->segment_starts.end(), pl.bounds.begin())) {
      continue;
    }
    for (size_t j = 0; j < pl.NumSegments(); ++j) {
      for (int i = 0; i < kNx; ++i) pl.State(j)[i] = w->segment_states[j](i);
    }
    for (size_t q = 0; q < pl.offset_channels.size(); ++q) {
      const int c = pl.offset_channels[q];
      if (w->offset_fitted[c] && std::isfinite(w->offset[c])) pl.offsets[q] = w->offset[c];
    }
  }
}

FitResult FitParametersFrom(const std::vector<FitLog>& logs, const Parameters& start,
                            const ParameterSpec& spec, const FitOptions& options,
                            const std::vector<LogEstimate>* warm) {
  FitResult res;
  // Rotor-speed scales (speed_scale.h): the fit runs on the logs at the start scale.
  const SpeedScaleInput scaled = PrepareSpeedScaleInput(logs, options);
  const FitOptions& o = scaled.active() ? scaled.options : options;
  FitProblem fp = SetUpFit(scaled.active() ? scaled.fit_logs : logs, start, spec, o, &res);
  if (warm) WarmStart(*warm, &fp);
  fp.speed.Init(scaled, fp.measurements, &res.dof);
  const ceres::Solver::Summary summary = SolveFit(spec, o, &fp, &res);
  CollectEstimate(spec, &fp, &res);
  if (!SetSolverStatus(summary, o, &res)) return res;

  // Analysis at the optimum: residuals, Jacobian, identifiability.
  const auto analysis_start = std::chrono::steady_clock::now();
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = fp.blocks_in_order;
  eo.residual_blocks = fp.residual_ids;
  eo.num_threads = o.num_threads;
  double cost = 0;
  std::vector<double> residuals;
  ceres::CRSMatrix jac;
  if (!fp.problem->Evaluate(eo, &cost, &residuals, nullptr, &jac)) {
    res.status = FitStatus::kFailed;
    res.message = "the model could not be evaluated at the fitted parameters";
    return res;
  }
  res.residual_variance = 2 * cost / static_cast<double>(res.dof);
  ResidualStatistics(fp, residuals, o, &res);
  SampleResiduals(fp, o, &res);
  int num_offsets = static_cast<int>(fp.speed.channels.size());  // offsets, then speed scales
  for (const PreparedLog& pl : fp.logs) num_offsets += static_cast<int>(pl.offsets.size());
  const Identifiability id = AnalyseIdentifiability(&jac, o, num_offsets, &res);
  StoreOffsetErrors(fp, id, &res);
  if (res.status == FitStatus::kIterationLimit) {
    ExplainIterationLimit(&res);
    return res;  // no covariance for a fit that did not converge
  }
  FindBoundsReached(spec, &res);
  res.solver.analysis_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - analysis_start).count();

  const auto covariance_start = std::chrono::steady_clock::now();
  const RowMajorMatrix C = num_offsets > 0 ? ReducedInformationCovariance(fp.layout, id, &res)
                                           : ThetaCovariance(fp, jac, id, o, &res);
  if (!fp.speed.empty()) res.covariance_info.message = SpeedScaleCovarianceNote();
  res.solver.covariance_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - covariance_start).count();
  ParameterCovariance(C, fp.layout, id, &res);
  AssessResidualLevel(&res);
  return res;
}

}  // namespace

FitResult FitParameters(const std::vector<FitLog>& logs, const Parameters& start,
                        const ParameterSpec& spec, const FitOptions& options) {
  return FitParametersFrom(logs, start, spec, options, nullptr);
}

FitResult FitParameters(const std::vector<FitLog>& logs, const Parameters& start,
                        const ParameterSpec& spec, const FitOptions& options,
                        const std::vector<LogEstimate>& warm) {
  return FitParametersFrom(logs, start, spec, options, &warm);
}

InitialStateEstimate EstimateInitialState(const Log& log, const Parameters& p,
                                          double window_seconds, const FitOptions& o) {
  InitialStateEstimate out;
  const std::vector<StateVector> guess = GuessStates(log, p);
  out.x0 = guess.front();
  PreparedLog pl;
  pl.log = &log;
  pl.name = log.source;
  for (int c = 0; c < kNx; ++c) pl.channels[c] = log.measured[c] && o.use_channel[c];
  std::vector<PreparedLog> one = {pl};
  std::vector<std::string> ignored;
  SetNoiseLevels(o, &one, &ignored);
  pl = one.front();
  // Window boundaries: every window_seconds; the first window alone unless
  // offsets are fitted, then the whole log (a remainder shorter than half a
  // window joins the last one).
  std::vector<int> offset_channels;
  for (int c = 0; c < kNx; ++c) {
    if (o.fit_offsets[c] && pl.channels[c]) offset_channels.push_back(c);
  }
  pl.bounds = {0};
  do {
    const size_t k0 = pl.bounds.back();
    size_t k = k0 + 1;
    while (k + 1 < log.size() && log.t[k] - log.t[k0] < window_seconds) ++k;
    pl.bounds.push_back(k);
  } while (!offset_channels.empty() && pl.bounds.back() + 1 < log.size());
  if (pl.bounds.size() > 2 &&
      log.t.back() - log.t[pl.bounds[pl.bounds.size() - 2]] < 0.5 * window_seconds) {
    pl.bounds.erase(pl.bounds.end() - 2);
  }
  std::array<double, kNumParameters> scale{};
  scale.fill(1.0);
  const std::array<bool, kNumParameters> linear{};
  const ThetaLayout layout = MakeLayout({}, p);  // every parameter a constant
  std::vector<SegmentData> windows;
  std::vector<StateVector> starts;
  for (size_t j = 0; j < pl.NumSegments(); ++j) {
    SegmentData d = MakeSegment(pl, j, o, scale, linear, layout);
    d.measure_last = j + 1 == pl.NumSegments();
    d.continuity = false;
    windows.push_back(d);
    starts.push_back(guess[pl.bounds[j]]);
  }
  const double first_window = log.t[pl.bounds[1]] - log.t[0];
  if (offset_channels.empty()) {
    const SegmentStateFit fit = FitSegmentState(windows.front(), out.x0, 100);
    if (!fit.converged) {
      out.message = "initial state fit on the first " + Fmt(first_window) +
                    " s did not converge: " + fit.message;
      return out;
    }
    out.x0 = fit.x;
    out.ok = true;
    return out;
  }
  const MultiSegmentStateFit fit =
      FitSegmentStatesAndOffsets(windows, starts, offset_channels, 100);
  if (!fit.converged) {
    out.message = "initial state and encoder offset fit on " + std::to_string(windows.size()) +
                  " windows of " + Fmt(window_seconds) + " s did not converge: " + fit.message;
    return out;
  }
  out.x0 = fit.x.front();
  out.num_windows = static_cast<int>(windows.size());
  for (size_t j = 0; j < offset_channels.size(); ++j) {
    const int c = offset_channels[j];
    out.offset_fitted[c] = true;
    out.offset[c] = fit.offsets[j];
    out.offset_std_error[c] = fit.offset_std_errors[j];
  }
  out.ok = true;
  return out;
}

}  // namespace trms

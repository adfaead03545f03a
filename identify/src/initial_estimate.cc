#include "trms/initial_estimate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <Eigen/Cholesky>

#include "trms/errors.h"
#include "trms/io.h"
#include "trms/model.h"

#include "equation_error.h"

namespace trms {

bool InitialEstimateOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(smoothing_sigma > 0 && std::isfinite(smoothing_sigma)))
    return fail("`smoothing_sigma` must be > 0 s");
  if (max_iterations < 1) return fail("`max_iterations` must be >= 1");
  if (num_threads < 1) return fail("`num_threads` must be >= 1");
  return true;
}

namespace {

using Sample = EquationErrorSample;

// Gaussian kernel smoothing, value and derivative of the same estimator:
//   v(t) = sum_j w_j(t) y_j / sum_j w_j(t),  w_j(t) = exp(-(t - s_j)^2 / (2 sigma^2)),
// and v'(t) exactly (the quotient rule), at t = t_k; the samples sit at
// s_j = t_j + shift (the inputs, held on [t_j, t_{j+1}), at the middle of
// their interval). Value and slope come from one filter, so that the
// smoothed rate is the slope of the smoothed angle and the linear terms of
// the model hold exactly between the smoothed signals (a Savitzky-Golay
// pair of a value and a slope filter does not have that property: at every
// step of the input it leaves an equation error of the order of the step).
struct Smoothed {
  std::vector<double> value, slope;
};
Smoothed Smooth(const std::vector<double>& t, const std::vector<double>& y, double sigma,
                double shift = 0) {
  const size_t n = y.size();
  Smoothed s;
  s.value.resize(n);
  s.slope.resize(n);
  const double reach = 4 * sigma;
  size_t lo = 0;
  for (size_t k = 0; k < n; ++k) {
    while (lo < n && t[lo] + shift < t[k] - reach) ++lo;
    double sw = 0, swy = 0, sd = 0, sdy = 0;
    for (size_t j = lo; j < n && t[j] + shift <= t[k] + reach; ++j) {
      const double z = (t[k] - t[j] - shift) / sigma;
      const double w = std::exp(-0.5 * z * z);
      const double dw = -z / sigma * w;  // d w / d t
      sw += w;
      swy += w * y[j];
      sd += dw;
      sdy += dw * y[j];
    }
    s.value[k] = swy / sw;
    s.slope[k] = (sdy * sw - swy * sd) / (sw * sw);
  }
  return s;
}

double MedianStep(const Log& log) {
  std::vector<double> dt(log.size() - 1);
  for (size_t k = 0; k + 1 < log.size(); ++k) dt[k] = log.t[k + 1] - log.t[k];
  std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

// The regression samples of one log (every `stride`-th interior sample).
std::vector<Sample> LogSamples(const Log& log, const std::string& name, double smoothing_sigma) {
  for (int c : {kOmegaM, kOmegaT}) {
    if (!log.measured[c]) {
      throw InputError(log.source + " (log " + name + "): `init` auto needs the rotor speeds " +
                       "omega_m and omega_t (in any unit); column " + StateName(c) +
                       " is missing; give them, or start from the parameter file (`init` "
                       "params; on angles-only logs the fit has reached the optimum from a file "
                       "2 to 5 times off every constant, given the iterations: docs/identify.md "
                       "\"Angles-only logs from a parameter file\")");
    }
  }
  for (int c : {kAlphaV, kAlphaH}) {
    if (!log.measured[c]) {
      throw InputError(log.source + " (log " + name + "): `init` auto needs the angle column " +
                       StateName(c));
    }
  }
  const size_t n = log.size();
  const double dt = MedianStep(log);
  const double sigma = std::max(smoothing_sigma, 1.5 * dt);
  auto column = [&](int c) {
    std::vector<double> y(n);
    for (size_t k = 0; k < n; ++k) y[k] = log.x[k](c);
    return y;
  };
  // Rates: smoothed, or the slope of the angle; accelerations: their slope.
  std::array<std::vector<double>, kNx> x;
  std::array<std::vector<double>, 4> acc;
  for (int c = 0; c < 2; ++c) {
    const Smoothed angle = Smooth(log.t, column(c), sigma);
    x[c] = angle.value;
    const Smoothed rate = Smooth(log.t, log.measured[c + 2] ? column(c + 2) : angle.slope, sigma);
    x[c + 2] = rate.value;
    acc[c] = rate.slope;
  }
  for (int c : {kOmegaM, kOmegaT}) {
    const Smoothed w = Smooth(log.t, column(c), sigma);
    x[c] = w.value;
    acc[c - 2] = w.slope;
  }
  std::array<Smoothed, kNu + kNd> inputs;
  for (int j = 0; j < kNu + kNd; ++j) {
    std::vector<double> v(n, 0.0);
    for (size_t k = 0; k < n; ++k) {
      if (j < kNu) {
        v[k] = log.u[k](j);
      } else if (log.has_disturbance) {
        v[k] = log.d[k](j - kNu);
      }
    }
    inputs[j] = Smooth(log.t, v, sigma, j < kNu ? 0.5 * dt : 0.0);
  }
  // The accelerations are filtered twice (unmeasured rates): two windows
  // from either end.
  const double margin = 8 * sigma;
  const size_t stride = std::max<size_t>(1, static_cast<size_t>(std::llround(0.04 / dt)));
  std::vector<Sample> out;
  for (size_t k = 0; k < n; k += stride) {
    if (log.t[k] - log.t.front() < margin || log.t.back() - log.t[k] < margin) continue;
    Sample s;
    for (int c = 0; c < kNx; ++c) s.x(c) = x[c][k];
    for (int r = 0; r < 4; ++r) s.acc(r) = acc[r][k];
    for (int j = 0; j < kNu; ++j) s.u(j) = inputs[j].value[k];
    for (int j = 0; j < kNd; ++j) s.d(j) = inputs[kNu + j].value[k];
    out.push_back(s);
  }
  if (out.size() < 10) {
    throw InputError(log.source + " (log " + name + "): too short for `init` auto (" +
                     std::to_string(out.size()) + " samples more than " + FormatDouble(margin) +
                     " s from either end)");
  }
  return out;
}

constexpr size_t kChunk = 64;


struct PassResult {
  std::array<double, kNumParameters> theta{};
  std::array<double, 4> rms{};       // at the solution
  std::array<double, 4> rms_start{};  // at theta0
  int iterations = 0;
  bool ok = false;
  std::string message;
};

// One weighted least-squares pass from theta0.
PassResult SolvePass(const std::vector<Sample>& samples, const Parameters& base,
                     const ParameterSpec& spec, const std::array<double, kNumParameters>& scale,
                     const std::array<bool, kNumParameters>& log_scale,
                     const std::array<double, kNumParameters>& theta0,
                     const std::array<double, 4>& weight, bool torque_form,
                     const InitialEstimateOptions& o) {
  PassResult out;
  out.theta = theta0;
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (size_t b = 0; b < samples.size(); b += kChunk) {
    const size_t count = std::min(kChunk, samples.size() - b);
    auto* cost =
        new EquationErrorCost(&samples[b], count, base, scale, log_scale, spec.free, weight,
                              torque_form);
    problem.AddResidualBlock(cost, nullptr, out.theta.data());
  }
  std::vector<int> held;
  for (int i = 0; i < kNumParameters; ++i) {
    if (!spec.free[i]) {
      held.push_back(i);
      continue;
    }
    const ParameterInfo& info = ParameterTable()[i];
    const double lo = std::max(spec.lower[i], info.lower);
    const double hi = std::min(spec.upper[i], info.upper);
    if (log_scale[i]) {
      // A floor of 1e-12 x scale keeps exp from underflowing.
      problem.SetParameterLowerBound(out.theta.data(), i,
                                     std::log(std::max(lo / scale[i], 1e-12)));
      if (std::isfinite(hi)) problem.SetParameterUpperBound(out.theta.data(), i, std::log(hi / scale[i]));
      continue;
    }
    const double lo_eff = (spec.lower_open[i] || info.lower_open) ? lo + 1e-6 * scale[i] : lo;
    if (std::isfinite(lo_eff)) problem.SetParameterLowerBound(out.theta.data(), i, lo_eff / scale[i]);
    if (std::isfinite(hi)) problem.SetParameterUpperBound(out.theta.data(), i, hi / scale[i]);
  }
  if (!held.empty()) {
    problem.SetManifold(out.theta.data(), new ceres::SubsetManifold(kNumParameters, held));
  }
  auto row_rms = [&](std::array<double, 4>* rms) {
    std::vector<double> res;
    ceres::Problem::EvaluateOptions eo;
    problem.Evaluate(eo, nullptr, &res, nullptr, nullptr);
    std::array<double, 4> sum{};
    for (size_t k = 0; k < res.size(); ++k) sum[k % 4] += res[k] * res[k];
    const double m = static_cast<double>(res.size() / 4);
    for (int r = 0; r < 4; ++r) (*rms)[r] = std::sqrt(sum[r] / m) / weight[r];
  };
  row_rms(&out.rms_start);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  so.num_threads = o.num_threads;
  so.function_tolerance = 1e-10;
  so.parameter_tolerance = 1e-10;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.iterations = static_cast<int>(summary.iterations.size());
  out.ok = summary.IsSolutionUsable() && std::isfinite(summary.final_cost);
  out.message = summary.message;
  if (!out.ok) return out;
  row_rms(&out.rms);
  return out;
}

}  // namespace

InitialEstimate EstimateInitialParameters(const std::vector<FitLog>& logs, const Parameters& base,
                                          const ParameterSpec& spec,
                                          const InitialEstimateOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throw InputError("init: " + why);
  if (logs.empty()) throw InputError("`logs`: no log to fit");
  std::vector<Sample> samples;
  for (const FitLog& fl : logs) {
    TRMS_DEMAND(fl.log != nullptr);
    CheckLogInput(*fl.log, base, "the parameter file");
    if (fl.log->size() < 5) throw InputError(fl.log->source + ": fewer than 5 rows");
    const std::vector<Sample> s = LogSamples(*fl.log, fl.name, options.smoothing_sigma);
    samples.insert(samples.end(), s.begin(), s.end());
  }
  InitialEstimate out;
  out.num_samples = samples.size();
  out.smoothing_sigma = options.smoothing_sigma;
  // Pass 1, the torque form: linear least squares in linear coordinates
  // p_i = scale_i theta_i (scale: the file's values), unit weights (every row
  // is in N m). Its optimum is unique and found from any start; but the yaw
  // and main-rotor equations are homogeneous in their constants (no known
  // torque: a voltage model's only torque scale is b2, in the pitch
  // equation), and their common scale is pinned only by the small coupling
  // terms (a2, a3, a4, a7 in the pitch equation): with noisy derivatives it
  // shrinks towards 0. Pass 2, the acceleration form, is invariant along
  // that scale: from pass 1 in log coordinates p_i = p1_i exp(theta_i),
  // where the common scale is one straight line, weighted by 1 / RMS of each
  // measured acceleration (the rotors' are 100 x the beam's).
  std::array<double, kNumParameters> scale{}, theta{};
  std::array<bool, kNumParameters> log_scale{};
  for (int i = 0; i < kNumParameters; ++i) {
    scale[i] = std::abs(base[i]) > 0 ? std::abs(base[i]) : std::abs(ParameterTable()[i].nominal);
    if (!(scale[i] > 0)) scale[i] = 1;
    theta[i] = base[i] / scale[i];
  }
  const PassResult p1 = SolvePass(samples, base, spec, scale, log_scale, theta, {1, 1, 1, 1},
                                  true, options);
  out.iterations += p1.iterations;
  if (!p1.ok) throw InputError("`init` auto: the equation-error regression failed: " + p1.message);
  Parameters mid = base;
  for (int i = 0; i < kNumParameters; ++i) {
    if (!spec.free[i]) continue;
    const ParameterInfo& info = ParameterTable()[i];
    const double v = scale[i] * p1.theta[i];
    // On an open bound (an inertia or thrust coefficient at ~0): the logs do
    // not say; the file's value is kept.
    const bool on_open_bound = (spec.lower_open[i] || info.lower_open) && v <= 1e-5 * scale[i];
    if (on_open_bound || !std::isfinite(v)) {
      out.kept.push_back(i);
    } else {
      mid[i] = v;
    }
  }
  if (!ValidateParameters(mid).empty()) mid = base;  // (then pass 2 starts from the file)
  std::array<double, 4> weight{};
  for (int r = 0; r < 4; ++r) {
    double sum = 0;
    for (const Sample& s : samples) sum += s.acc(r) * s.acc(r);
    const double rms = std::sqrt(sum / static_cast<double>(samples.size()));
    weight[r] = rms > 0 ? 1.0 / rms : 1.0;
    out.acceleration_rms[r] = rms;
  }
  for (int i = 0; i < kNumParameters; ++i) {
    const ParameterInfo& info = ParameterTable()[i];
    scale[i] = std::abs(mid[i]) > 0 ? std::abs(mid[i]) : std::abs(info.nominal);
    if (!(scale[i] > 0)) scale[i] = 1;
    log_scale[i] = info.lower == 0 && mid[i] > 0;
    theta[i] = log_scale[i] ? 0.0 : mid[i] / scale[i];
  }
  const PassResult p2 = SolvePass(samples, mid, spec, scale, log_scale, theta, weight, false, options);
  out.iterations += p2.iterations;
  if (!p2.ok) throw InputError("`init` auto: the equation-error regression failed: " + p2.message);
  out.start_equation_rms = p2.rms_start;
  out.equation_rms = p2.rms;
  out.start = mid;
  for (int i = 0; i < kNumParameters; ++i) {
    if (!spec.free[i]) continue;
    out.start[i] = log_scale[i] ? scale[i] * std::exp(p2.theta[i]) : scale[i] * p2.theta[i];
    if (std::find(out.kept.begin(), out.kept.end(), i) == out.kept.end()) out.estimated.push_back(i);
  }
  // A kept value may make the set invalid with the estimated ones (M SPD):
  // then the file's values throughout the mass matrix.
  if (!ValidateParameters(out.start).empty()) {
    throw InputError("`init` auto: the equation-error estimate is not a valid parameter set: " +
                     ValidateParameters(out.start).front());
  }
  // The yaw inertia a4 cos^2 + a5: logs that hold the pitch near one angle
  // determine only its value there, not the split, and a split with a5 ~ 0
  // puts the start on the edge of the domain (M positive definite at every
  // pitch needs a5 (a1 - a6) > a2^2), where the fit's first steps leave it
  // (measured: every step rejected, the fit stopped at 59 x the noise). A
  // split with a5 below a quarter of the file's share keeps the value at the
  // logs' mean cos^2 and takes the file's split.
  if (spec.free[kA4] && spec.free[kA5] && base[kA4] >= 0 && base[kA5] > 0) {
    double c2 = 0;
    for (const Sample& s : samples) c2 += std::cos(s.x(kAlphaV)) * std::cos(s.x(kAlphaV));
    c2 /= static_cast<double>(samples.size());
    const double i22 = out.start[kA4] * c2 + out.start[kA5];
    const double share_file = base[kA5] / (base[kA4] * c2 + base[kA5]);
    if (i22 > 0 && out.start[kA5] < 0.25 * share_file * i22) {
      Parameters split = out.start;
      split[kA5] = share_file * i22;
      split[kA4] = (1 - share_file) * i22 / c2;
      if (ValidateParameters(split).empty()) {
        out.start = split;
        out.yaw_inertia_split_from_params = true;
      }
    }
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace trms

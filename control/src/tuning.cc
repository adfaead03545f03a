#include "trms/tuning.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "trms/controller.h"
#include "trms/errors.h"
#include "trms/io.h"
#include "trms/metrics.h"
#include "trms/robust_tuning.h"
#include "trms/yaml_util.h"

namespace trms {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRegularCap = 0.99 * kFailurePenalty;

double Lerp(double lo, double hi, double z) { return lo + (hi - lo) * z; }
double Unlerp(double lo, double hi, double v) { return (v - lo) / (hi - lo); }

}  // namespace

TuningBounds::TuningBounds() {
  for (int i = 0; i < kNx; ++i) log10_q_lower[i] = log10_q_upper[i] = kNaN;
  for (int i = 0; i < kNu; ++i) log10_r_lower[i] = log10_r_upper[i] = kNaN;
  log10_r_min_lower = log10_r_min_upper = log10_r_max_lower = log10_r_max_upper = kNaN;
  c_hat_filter_lower = c_hat_filter_upper = reference_filter_lower = reference_filter_upper = kNaN;
  for (int i = 0; i < kNz; ++i) log10_process_noise_lower[i] = log10_process_noise_upper[i] = kNaN;
  for (int i = 0; i < kNd; ++i) {
    log10_disturbance_rate_noise_lower[i] = log10_disturbance_rate_noise_upper[i] = kNaN;
  }
  for (int i = 0; i < kNx; ++i) {
    log10_measurement_noise_lower[i] = log10_measurement_noise_upper[i] = kNaN;
  }
}

namespace {
// The estimator entries in the decision vector: process-noise indices (> 0 at
// the start), then the measured channels.
std::vector<int> TunedProcessNoise(const ControllerConfig& c) {
  std::vector<int> out;
  if (!c.estimator.enabled()) return out;
  for (int i = 0; i < kNz; ++i) {
    if (c.estimator.process_noise(i) > 0) out.push_back(i);
  }
  return out;
}
// With an integrated-random-walk disturbance: its rate noises (> 0 at the
// start; indices into d_v, d_h).
std::vector<int> TunedDisturbanceRateNoise(const ControllerConfig& c) {
  std::vector<int> out;
  if (!c.estimator.enabled() ||
      c.estimator.disturbance_model != DisturbanceModel::kIntegratedRandomWalk) {
    return out;
  }
  for (int i = 0; i < kNd; ++i) {
    if (c.estimator.disturbance_rate_noise(i) > 0) out.push_back(i);
  }
  return out;
}
std::vector<int> TunedMeasurementNoise(const ControllerConfig& c) {
  return c.estimator.enabled() ? c.estimator.measured : std::vector<int>();
}
}  // namespace

int NumTuned(const ControllerConfig& start) {
  return kNumTuned + static_cast<int>(TunedProcessNoise(start).size() +
                                      TunedDisturbanceRateNoise(start).size() +
                                      TunedMeasurementNoise(start).size());
}

void TuningBounds::Resolve(const ControllerConfig& start) {
  for (int i = 0; i < kNx; ++i) {
    const double q = std::log10(start.Q(i, i));
    if (std::isnan(log10_q_lower[i])) log10_q_lower[i] = q - 3;
    if (std::isnan(log10_q_upper[i])) log10_q_upper[i] = q + 3;
  }
  for (int i = 0; i < kNu; ++i) {
    const double r = std::log10(start.R(i, i));
    if (std::isnan(log10_r_lower[i])) log10_r_lower[i] = r - 3;
    if (std::isnan(log10_r_upper[i])) log10_r_upper[i] = r + 3;
  }
  auto fill = [](double* v, double value) {
    if (std::isnan(*v)) *v = value;
  };
  fill(&log10_r_min_lower, std::min(-1.0, std::log10(start.R_min)));
  fill(&log10_r_min_upper, 0.0);
  fill(&log10_r_max_lower, 0.0);
  fill(&log10_r_max_upper, std::max(2.0, std::log10(start.R_max)));
  fill(&c_hat_filter_lower, 0.0);
  fill(&c_hat_filter_upper, std::max(0.5, 2 * start.c_hat_filter));
  fill(&reference_filter_lower, 0.0);
  fill(&reference_filter_upper, std::max(0.5, 2 * start.reference_filter));
  for (int i : TunedProcessNoise(start)) {
    const double q = std::log10(start.estimator.process_noise(i));
    fill(&log10_process_noise_lower[i], q - 2);
    fill(&log10_process_noise_upper[i], q + 2);
  }
  for (int i : TunedDisturbanceRateNoise(start)) {
    const double q = std::log10(start.estimator.disturbance_rate_noise(i));
    fill(&log10_disturbance_rate_noise_lower[i], q - 2);
    fill(&log10_disturbance_rate_noise_upper[i], q + 2);
  }
  for (int i : TunedMeasurementNoise(start)) {
    const double r = std::log10(start.estimator.measurement_noise(i));
    fill(&log10_measurement_noise_lower[i], r - 1);
    fill(&log10_measurement_noise_upper[i], r + 1);
  }
}

bool TuningBounds::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  // Q and R are searched on a log scale; a range reaching beyond double's
  // (e.g. the default 3 decades around an R of 1e308) is named as such,
  // never as "inf is not below inf".
  auto check = [&](const char* name, int i, double lo, double hi) {
    const std::string what = std::string("tuning bounds: ") + name + "[" + std::to_string(i) + "]";
    if (!(std::abs(lo) <= 300 && std::abs(hi) <= 300)) {
      return fail(what + ": the range [1e" + FormatDouble(std::round(lo * 1e3) / 1e3) + ", 1e" +
                  FormatDouble(std::round(hi * 1e3) / 1e3) +
                  "] leaves [1e-300, 1e300] (without a `tuning:` entry it is 3 decades either side "
                  "of the start's value)");
    }
    if (!(lo < hi)) {
      return fail(what + ": lower " + FormatDouble(std::pow(10, lo)) + " is not below upper " +
                  FormatDouble(std::pow(10, hi)));
    }
    return true;
  };
  for (int i = 0; i < kNx; ++i) {
    if (!check("Q", i, log10_q_lower[i], log10_q_upper[i])) return false;
  }
  for (int i = 0; i < kNu; ++i) {
    if (!check("R", i, log10_r_lower[i], log10_r_upper[i])) return false;
  }
  if (!(0 < mu_lower && mu_lower < mu_upper && mu_upper < 1)) {
    return fail("tuning bounds: mu: need 0 < lower < upper < 1, got [" + FormatDouble(mu_lower) +
                ", " + FormatDouble(mu_upper) + "]");
  }
  if (!(1 < gamma_lower && gamma_lower < gamma_upper && std::isfinite(gamma_upper))) {
    return fail("tuning bounds: gamma: need 1 < lower < upper, got [" +
                FormatDouble(gamma_lower) + ", " + FormatDouble(gamma_upper) + "]");
  }
  auto range = [](double lo, double hi) {
    return "[" + FormatDouble(lo) + ", " + FormatDouble(hi) + "]";
  };
  if (!(log10_r_min_lower >= -300 && log10_r_min_lower < log10_r_min_upper &&
        log10_r_min_upper <= 0)) {
    return fail("tuning bounds: R_min: need 0 < lower < upper <= 1, got " +
                range(std::pow(10, log10_r_min_lower), std::pow(10, log10_r_min_upper)));
  }
  if (!(log10_r_max_lower >= 0 && log10_r_max_lower < log10_r_max_upper &&
        log10_r_max_upper <= 300)) {
    return fail("tuning bounds: R_max: need 1 <= lower < upper <= 1e300, got " +
                range(std::pow(10, log10_r_max_lower), std::pow(10, log10_r_max_upper)));
  }
  if (!(c_hat_filter_lower >= 0 && c_hat_filter_lower < c_hat_filter_upper &&
        c_hat_filter_upper <= 1e3)) {
    return fail("tuning bounds: c_hat_filter: need 0 <= lower < upper <= 1000 s, got " +
                range(c_hat_filter_lower, c_hat_filter_upper));
  }
  if (!(reference_filter_lower >= 0 && reference_filter_lower < reference_filter_upper &&
        reference_filter_upper <= 1e3)) {
    return fail("tuning bounds: reference_filter: need 0 <= lower < upper <= 1000 s, got " +
                range(reference_filter_lower, reference_filter_upper));
  }
  // The estimator's: NaN when not resolved for an estimator (not searched).
  auto noise = [&](const std::string& key, int i, double lo, double hi) {
    if (std::isnan(lo) && std::isnan(hi)) return true;
    if (!(lo >= -300 && lo < hi && hi <= 6)) {
      return fail("tuning bounds: " + key + "." + AugmentedStateName(i) +
                  ": need 1e-300 <= lower < upper <= 1e6, got " +
                  range(std::pow(10, lo), std::pow(10, hi)));
    }
    return true;
  };
  for (int i = 0; i < kNz; ++i) {
    if (!noise("process_noise", i, log10_process_noise_lower[i], log10_process_noise_upper[i])) {
      return false;
    }
  }
  for (int i = 0; i < kNd; ++i) {
    // Named by the disturbance (d_v, d_h: augmented states kNx + i).
    if (!noise("disturbance_rate_noise", kNx + i, log10_disturbance_rate_noise_lower[i],
               log10_disturbance_rate_noise_upper[i])) {
      return false;
    }
  }
  for (int i = 0; i < kNx; ++i) {
    if (!noise("measurement_noise", i, log10_measurement_noise_lower[i],
               log10_measurement_noise_upper[i])) {
      return false;
    }
  }
  return true;
}

void LoadTuningBounds(const std::string& path, TuningBounds* b) {
  const YAML::Node root = LoadYamlFile(path);
  if (!root.IsMap() || !root["tuning"]) return;
  const YAML::Node t = root["tuning"];
  if (!t.IsMap()) throw InputError(YamlWhere(path, t) + ": tuning: expected a map of bounds");
  YamlRejectUnknownKeys(path, t,
                        {"Q_lower", "Q_upper", "R_lower", "R_upper", "mu", "gamma", "R_min",
                         "R_max", "c_hat_filter", "reference_filter", "process_noise",
                         "disturbance_rate_noise", "measurement_noise"},
                        "tuning");
  auto list = [&](const char* key, size_t n) {
    std::vector<double> v = YamlNumbers(path, t[key], std::string("tuning.") + key);
    if (v.size() != n) {
      throw InputError(YamlWhere(path, t[key]) + ": tuning." + key + ": expected " +
                       std::to_string(n) + " numbers, got " + std::to_string(v.size()));
    }
    return v;
  };
  auto log_list = [&](const char* key, size_t n, double* out) {
    if (!t[key]) return;
    const std::vector<double> v = list(key, n);
    for (size_t i = 0; i < n; ++i) {
      if (!(v[i] > 0)) {
        throw InputError(YamlWhere(path, t[key]) + ": tuning." + key + "[" + std::to_string(i) +
                         "] = " + FormatDouble(v[i]) + ": must be > 0 (searched in log scale)");
      }
      out[i] = std::log10(v[i]);
    }
  };
  log_list("Q_lower", kNx, b->log10_q_lower);
  log_list("Q_upper", kNx, b->log10_q_upper);
  log_list("R_lower", kNu, b->log10_r_lower);
  log_list("R_upper", kNu, b->log10_r_upper);
  if (t["mu"]) {
    const std::vector<double> v = list("mu", 2);
    b->mu_lower = v[0];
    b->mu_upper = v[1];
  }
  if (t["gamma"]) {
    const std::vector<double> v = list("gamma", 2);
    b->gamma_lower = v[0];
    b->gamma_upper = v[1];
  }
  // R_min, R_max are searched in log10: their bounds must be > 0 (the ranges
  // are checked by TuningBounds::IsValid).
  auto log_pair = [&](const char* key, double* lo, double* hi) {
    if (!t[key]) return;
    const std::vector<double> v = list(key, 2);
    for (size_t i = 0; i < 2; ++i) {
      if (!(v[i] > 0)) {
        throw InputError(YamlWhere(path, t[key]) + ": tuning." + key + "[" + std::to_string(i) +
                         "] = " + FormatDouble(v[i]) + ": must be > 0 (searched in log scale)");
      }
    }
    *lo = std::log10(v[0]);
    *hi = std::log10(v[1]);
  };
  log_pair("R_min", &b->log10_r_min_lower, &b->log10_r_min_upper);
  log_pair("R_max", &b->log10_r_max_lower, &b->log10_r_max_upper);
  auto pair = [&](const char* key, double* lo, double* hi) {
    if (!t[key]) return;
    const std::vector<double> v = list(key, 2);
    *lo = v[0];
    *hi = v[1];
  };
  pair("c_hat_filter", &b->c_hat_filter_lower, &b->c_hat_filter_upper);
  pair("reference_filter", &b->reference_filter_lower, &b->reference_filter_upper);
  // {name: [low, high]} of the estimator's noise std devs (log10, > 0).
  // `first`: the augmented-state index of entry 0 (disturbance_rate_noise is
  // keyed by d_v, d_h).
  auto named = [&](const char* key, int n, double* lo, double* hi, int first = 0) {
    const YAML::Node m = t[key];
    if (!m) return;
    if (!m.IsMap()) {
      throw InputError(YamlWhere(path, m) + ": tuning." + key +
                       ": expected a map of channel -> [low, high]");
    }
    for (const auto& kv : m) {
      const std::string name = kv.first.as<std::string>();
      int i = -1;
      for (int j = 0; j < n; ++j) {
        if (name == AugmentedStateName(first + j)) i = j;
      }
      const std::string k = std::string("tuning.") + key + "." + name;
      if (i < 0) throw InputError(YamlWhere(path, kv.first) + ": " + k + ": unknown channel");
      const std::vector<double> v = YamlNumbers(path, kv.second, k);
      if (v.size() != 2 || !(v[0] > 0 && v[1] > 0)) {
        throw InputError(YamlWhere(path, kv.second) + ": " + k +
                         ": expected [low, high], both > 0 (searched in log scale)");
      }
      lo[i] = std::log10(v[0]);
      hi[i] = std::log10(v[1]);
    }
  };
  named("process_noise", kNz, b->log10_process_noise_lower, b->log10_process_noise_upper);
  named("disturbance_rate_noise", kNd, b->log10_disturbance_rate_noise_lower,
        b->log10_disturbance_rate_noise_upper, kNx);
  named("measurement_noise", kNx, b->log10_measurement_noise_lower,
        b->log10_measurement_noise_upper);
}

bool TuningOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!bounds.IsValid(why)) return false;
  if (budget < 1) return fail("`budget` must be >= 1 evaluation, got " + std::to_string(budget));
  const int lambda = population > 0 ? population : kDefaultTuningPopulation;
  if (budget < lambda) {
    return fail("`budget` " + std::to_string(budget) + " is below one generation (" +
                std::to_string(lambda) + " candidates)");
  }
  if (!(time_limit_s >= 0)) return fail("`time_limit_s` must be >= 0");
  if (!(effort_weight >= 0 && std::isfinite(effort_weight))) {
    return fail("effort weight must be finite and >= 0");
  }
  if (!(sigma0 > 0 && sigma0 <= 1)) return fail("sigma0 must be in (0, 1]");
  if (robust < 0) return fail("`robust` must be >= 0");
  if (robust > 0 && family == PlantFamily::kDistribution && !distribution) {
    return fail("`robust` needs `distribution` (the plants' distribution, from an identification report)");
  }
  if (family == PlantFamily::kCorners && !(family_spread > 0 && family_spread < 1)) {
    return fail("`family_spread` must be in (0, 1), got " + FormatDouble(family_spread));
  }
  if (threads < 0) return fail("`threads` must be >= 0");
  return closed_loop.IsValid(why);
}

ControllerConfig ConfigFromDecision(const ControllerConfig& start, const TuningBounds& b,
                                    const Eigen::VectorXd& z) {
  TRMS_DEMAND(z.size() == NumTuned(start));
  ControllerConfig c = start;
  Eigen::Matrix<double, kNx, 1> sq;
  for (int i = 0; i < kNx; ++i) {
    const double q = std::pow(10.0, Lerp(b.log10_q_lower[i], b.log10_q_upper[i], z(i)));
    sq(i) = std::sqrt(q / start.Q(i, i));
  }
  c.Q = sq.asDiagonal() * start.Q * sq.asDiagonal();
  Eigen::Matrix<double, kNu, 1> sr;
  for (int i = 0; i < kNu; ++i) {
    const double r = std::pow(10.0, Lerp(b.log10_r_lower[i], b.log10_r_upper[i], z(kNx + i)));
    sr(i) = std::sqrt(r / start.R(i, i));
  }
  c.R = sr.asDiagonal() * start.R * sr.asDiagonal();
  c.mu = Lerp(b.mu_lower, b.mu_upper, z(8));
  c.gamma = Lerp(b.gamma_lower, b.gamma_upper, z(9));
  // Clamped: 10^0 may round off 1 by an ulp.
  c.R_min = std::min(1.0, std::pow(10.0, Lerp(b.log10_r_min_lower, b.log10_r_min_upper, z(10))));
  c.R_max = std::max(1.0, std::pow(10.0, Lerp(b.log10_r_max_lower, b.log10_r_max_upper, z(11))));
  c.c_hat_filter = std::max(0.0, Lerp(b.c_hat_filter_lower, b.c_hat_filter_upper, z(12)));
  c.reference_filter =
      std::max(0.0, Lerp(b.reference_filter_lower, b.reference_filter_upper, z(13)));
  int k = kNumTuned;
  for (int i : TunedProcessNoise(start)) {
    c.estimator.process_noise(i) = std::pow(
        10.0, Lerp(b.log10_process_noise_lower[i], b.log10_process_noise_upper[i], z(k++)));
  }
  for (int i : TunedDisturbanceRateNoise(start)) {
    c.estimator.disturbance_rate_noise(i) =
        std::pow(10.0, Lerp(b.log10_disturbance_rate_noise_lower[i],
                            b.log10_disturbance_rate_noise_upper[i], z(k++)));
  }
  for (int i : TunedMeasurementNoise(start)) {
    c.estimator.measurement_noise(i) = std::pow(
        10.0, Lerp(b.log10_measurement_noise_lower[i], b.log10_measurement_noise_upper[i], z(k++)));
  }
  return c;
}

Eigen::VectorXd DecisionFromConfig(const ControllerConfig& c, const TuningBounds& b) {
  Eigen::VectorXd z(NumTuned(c));
  for (int i = 0; i < kNx; ++i) {
    z(i) = Unlerp(b.log10_q_lower[i], b.log10_q_upper[i], std::log10(c.Q(i, i)));
  }
  for (int i = 0; i < kNu; ++i) {
    z(kNx + i) = Unlerp(b.log10_r_lower[i], b.log10_r_upper[i], std::log10(c.R(i, i)));
  }
  z(8) = Unlerp(b.mu_lower, b.mu_upper, c.mu);
  z(9) = Unlerp(b.gamma_lower, b.gamma_upper, c.gamma);
  z(10) = Unlerp(b.log10_r_min_lower, b.log10_r_min_upper, std::log10(c.R_min));
  z(11) = Unlerp(b.log10_r_max_lower, b.log10_r_max_upper, std::log10(c.R_max));
  z(12) = Unlerp(b.c_hat_filter_lower, b.c_hat_filter_upper, c.c_hat_filter);
  z(13) = Unlerp(b.reference_filter_lower, b.reference_filter_upper, c.reference_filter);
  int k = kNumTuned;
  for (int i : TunedProcessNoise(c)) {
    z(k++) = Unlerp(b.log10_process_noise_lower[i], b.log10_process_noise_upper[i],
                    std::log10(c.estimator.process_noise(i)));
  }
  for (int i : TunedDisturbanceRateNoise(c)) {
    z(k++) = Unlerp(b.log10_disturbance_rate_noise_lower[i], b.log10_disturbance_rate_noise_upper[i],
                    std::log10(c.estimator.disturbance_rate_noise(i)));
  }
  for (int i : TunedMeasurementNoise(c)) {
    z(k++) = Unlerp(b.log10_measurement_noise_lower[i], b.log10_measurement_noise_upper[i],
                    std::log10(c.estimator.measurement_noise(i)));
  }
  return z.cwiseMax(0.0).cwiseMin(1.0);
}

std::vector<Parameters> TuningPlants(const TuningOptions& options, const Parameters& model) {
  if (options.family == PlantFamily::kCorners) {
    return CornerPlants(model, options.family_spread, options.robust, options.seed);
  }
  return TuningPlants(options);
}

std::vector<Parameters> TuningPlants(const TuningOptions& options) {
  if (options.family == PlantFamily::kCorners && options.robust > 0) {
    throw InputError("`family`: the corner family perturbs the model: TuningPlants(options, model)");
  }
  std::vector<Parameters> plants;
  for (int k = 0; k < options.robust; ++k) {
    plants.push_back(DrawPlant(*options.distribution, options.seed, static_cast<uint64_t>(k)).params);
  }
  return plants;
}

namespace {

// One scenario on one plant.
ScenarioCost RunScenarioCost(const Parameters& model, const ControllerConfig& config,
                             const Scenario& sc, const Parameters& plant,
                             const TuningOptions& options) {
  ScenarioCost out;
  out.scenario = sc.name;
  std::unique_ptr<Controller> ctrl = MakeController(config, model);
  const ClosedLoopResult r = RunClosedLoop(sc, plant, *ctrl, options.closed_loop);
  const double T = std::max(sc.duration - sc.transient, 1e-9);
  if (!r.ok()) {
    out.failure = r.message;
    out.cost = kFailurePenalty * (2.0 - std::clamp(r.failure_time / sc.duration, 0.0, 1.0));
    return out;
  }
  const size_t n = r.size();
  Eigen::VectorXd t(n);
  Eigen::MatrixXd e(n, kNy), u(n, kNu), w(n, kNy);
  for (size_t k = 0; k < n; ++k) {
    t(k) = r.t[k];
    e.row(k) = (r.w[k] - r.y[k]).transpose();
    u.row(k) = r.u[k].transpose();
    w.row(k) = r.w[k].transpose();
  }
  const WindowMetrics m =
      ComputeWindowMetrics(t, e, u, config.u_min, config.u_max, sc.transient);
  // The reference's own size over the same window (same quadrature).
  const WindowMetrics wm = ComputeWindowMetrics(t, w, Eigen::MatrixXd(n, 0), Eigen::VectorXd(),
                                                Eigen::VectorXd(), sc.transient);
  if (m.status != MetricsStatus::kOk || wm.status != MetricsStatus::kOk) {
    out.failure = m.status != MetricsStatus::kOk ? m.message : wm.message;
    out.cost = kFailurePenalty * 2.0;
    return out;
  }
  double cost = 0;
  for (int a = 0; a < kNy; ++a) {
    out.rmse_after[a] = m.channels[a].rmse;
    out.ise_after[a] = m.channels[a].ise;
    out.iae_after[a] = m.channels[a].iae;
    if (options.cost == TrackingCost::kIse) {
      cost += m.channels[a].ise / std::max(wm.channels[a].ise, T * 1e-4);
    } else {
      cost += m.channels[a].iae / std::max(wm.channels[a].iae, T * 1e-2);
    }
  }
  for (int i = 0; i < kNu; ++i) {
    out.effort_after[i] = m.inputs[i].effort;
    const double umax = std::max(std::abs(config.u_min(i)), std::abs(config.u_max(i)));
    cost += options.effort_weight * m.inputs[i].effort / (T * umax * umax);
  }
  if (!std::isfinite(cost)) {
    out.failure = "non-finite cost";
    out.cost = kFailurePenalty * 2.0;
    return out;
  }
  out.ok = true;
  out.cost = std::min(cost, kRegularCap);
  return out;
}

}  // namespace

double EvaluateTuningObjective(const Parameters& model, const ControllerConfig& config,
                               const std::vector<Scenario>& scenarios,
                               const std::vector<Parameters>& plants, const TuningOptions& options,
                               std::vector<ScenarioCost>* per_scenario) {
  TRMS_DEMAND(!scenarios.empty());
  const double norm = 1.0 / (2.0 * static_cast<double>(scenarios.size()));
  auto plant_cost = [&](const Parameters* plant, std::vector<ScenarioCost>* rows) {
    double j = 0;
    bool failed = false;
    double worst_failure = 0;
    for (const Scenario& sc : scenarios) {
      const Parameters p = sc.PlantFrom(plant ? *plant : (sc.plant ? *sc.plant : model));
      ScenarioCost c = RunScenarioCost(model, config, sc, p, options);
      if (!c.ok) {
        failed = true;
        worst_failure = std::max(worst_failure, c.cost);
      } else {
        j += c.cost;
      }
      if (rows) rows->push_back(c);
    }
    // Any failed scenario makes the candidate a failure, ranked by how early.
    return failed ? worst_failure : std::min(j * norm, kRegularCap);
  };
  if (plants.empty()) return plant_cost(nullptr, per_scenario);
  std::vector<double> costs;
  if (options.include_nominal) costs.push_back(plant_cost(nullptr, per_scenario));
  for (const Parameters& p : plants) costs.push_back(plant_cost(&p, nullptr));
  if (per_scenario && !options.include_nominal) plant_cost(nullptr, per_scenario);  // for the report
  // A candidate failing on any plant is a failure, ranked by its earliest one.
  double worst = 0, mean = 0;
  for (const double c : costs) {
    worst = std::max(worst, c);
    mean += c / static_cast<double>(costs.size());
  }
  if (worst >= kFailurePenalty) return worst;
  return options.robust_statistic == RobustStatistic::kMean ? mean : worst;
}

double CandidateCost(const Parameters& model, const ControllerConfig& start,
                     const std::vector<Scenario>& scenarios, const std::vector<Parameters>& plants,
                     const TuningOptions& options, const Eigen::VectorXd& normalised) {
  const ControllerConfig c = ConfigFromDecision(start, options.bounds, normalised);
  std::string why;
  if (!c.IsValid(&why)) return kFailurePenalty * 2.0;
  return EvaluateTuningObjective(model, c, scenarios, plants, options);
}

TuningResult Tune(const Parameters& model, const ControllerConfig& start_in,
                  const std::vector<Scenario>& scenarios, const TuningOptions& options_in,
                  const GenerationEvaluator& evaluator,
                  const std::function<void(const TuningProgress&)>& progress) {
  if (scenarios.empty()) throw InputError("`scenarios`: no scenario given");
  if (start_in.type != ControllerType::kRhLqr) {
    throw InputError("tune: the start controller must be of type rh_lqr (Q, R, mu and gamma are "
                     "the adaptive controller's)");
  }
  TuningOptions options = options_in;
  options.bounds.Resolve(start_in);
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  // Every plant must take the model's input (volts for a voltage model).
  for (const Scenario& sc : scenarios) {
    if (sc.plant) CheckSameInput(model, "the controller's model", *sc.plant, sc.plant_path);
  }
  if (options.distribution) {
    CheckSameInput(model, "the controller's model", options.distribution->estimate,
                   options.distribution->source);
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&]() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const std::vector<Parameters> plants = TuningPlants(options, model);
  TuningResult result;
  result.start = start_in;
  // The start as the optimiser sees it (clipped into the box).
  const Eigen::VectorXd z0 = DecisionFromConfig(start_in, options.bounds);
  result.start_cost =
      EvaluateTuningObjective(model, start_in, scenarios, plants, options, &result.start_metrics);

  CmaesOptions co;
  co.lambda = options.population > 0 ? options.population : kDefaultTuningPopulation;
  co.sigma0 = options.sigma0;
  co.lower.assign(static_cast<size_t>(NumTuned(start_in)), 0.0);
  co.upper.assign(static_cast<size_t>(NumTuned(start_in)), 1.0);
  co.seed = options.seed;
  co.max_evaluations = options.budget;
  co.stagnation_generations = options.stagnation_generations;
  co.restarts = options.restarts;
  co.tol_fun = 1e-9;
  co.tol_x = 1e-6;
  Cmaes cma(z0, co);
  GenerationEvaluator eval = evaluator;
  if (!eval) {
    eval = [&](const std::vector<Eigen::VectorXd>& xs) {
      return EvaluateParallel(
          xs,
          [&](const Eigen::VectorXd& z, size_t) {
            return CandidateCost(model, start_in, scenarios, plants, options, z);
          },
          options.threads);
    };
  }
  Eigen::VectorXd best_z = z0;
  double best = result.start_cost;
  // The best candidates below the start's cost, best first: the guard's
  // fall-backs when the best one fails where the start succeeds.
  constexpr size_t kArchive = 12;
  std::vector<std::pair<double, Eigen::VectorXd>> archive;
  while (!cma.Done()) {
    const std::vector<Eigen::VectorXd>& xs = cma.Ask();
    const std::vector<double> costs = eval(xs);
    TRMS_DEMAND(costs.size() == xs.size());
    int failed = 0;
    for (const double c : costs) failed += c >= kFailurePenalty ? 1 : 0;
    result.failed_evaluations += failed;
    result.failed_per_generation.push_back(failed);
    for (size_t i = 0; i < costs.size(); ++i) {
      if (costs[i] < best) {
        best = costs[i];
        best_z = xs[i];
      }
      if (options.robustness_check && costs[i] < result.start_cost &&
          (archive.size() < kArchive || costs[i] < archive.back().first)) {
        archive.emplace_back(costs[i], xs[i]);
        // Stable: of equal costs the earlier candidate stays first.
        std::stable_sort(archive.begin(), archive.end(),
                         [](const auto& a, const auto& b) { return a.first < b.first; });
        if (archive.size() > kArchive) archive.pop_back();
      }
    }
    std::vector<double> sorted = costs;
    std::sort(sorted.begin(), sorted.end());
    CmaesGenerationRecord rec;
    rec.generation = cma.generation() + 1;
    rec.best_cost = sorted.front();
    rec.median_cost = sorted[sorted.size() / 2];
    cma.Tell(costs);
    rec.evaluations = cma.evaluations();
    rec.best_so_far = best;
    rec.sigma = cma.sigma();
    result.history.push_back(rec);
    if (progress) {
      TuningProgress p;
      p.generation = rec.generation;
      p.evaluations = rec.evaluations;
      p.best = best;
      p.median = rec.median_cost;
      p.sigma = rec.sigma;
      p.elapsed_s = elapsed();
      const double per_eval = p.elapsed_s / std::max<int64_t>(1, rec.evaluations);
      p.eta_s = per_eval * static_cast<double>(options.budget - rec.evaluations);
      if (options.time_limit_s > 0) p.eta_s = std::min(p.eta_s, options.time_limit_s - p.elapsed_s);
      progress(p);
    }
    if (options.time_limit_s > 0 && elapsed() >= options.time_limit_s) {
      result.stop_reason = "time_limit";
      break;
    }
  }
  if (result.stop_reason.empty()) result.stop_reason = CmaesStopName(cma.stop_reason());
  result.evaluations = cma.evaluations();
  result.generations = cma.generation();
  // Never return something worse than the start.
  if (best < result.start_cost) {
    result.best = ConfigFromDecision(start_in, options.bounds, best_z);
    result.best_cost = best;
  } else {
    result.best = start_in;
    result.best_cost = result.start_cost;
  }
  if (options.robustness_check) {
    std::vector<ControllerConfig> ranked;
    for (const auto& [c, z] : archive) ranked.push_back(ConfigFromDecision(start_in, options.bounds, z));
    int chosen = -1;
    result.robustness_check =
        GuardAgainstRegressions(model, start_in, ranked, scenarios, plants, options, &chosen);
    if (chosen < 0) {
      result.best = start_in;
      result.best_cost = result.start_cost;
    } else {
      result.best = ranked[static_cast<size_t>(chosen)];
      result.best_cost = archive[static_cast<size_t>(chosen)].first;
    }
  }
  EvaluateTuningObjective(model, result.best, scenarios, plants, options, &result.best_metrics);
  result.improvement_percent =
      result.start_cost > 0 ? 100.0 * (result.start_cost - result.best_cost) / result.start_cost : 0;
  result.wall_seconds = elapsed();
  return result;
}

}  // namespace trms

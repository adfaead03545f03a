#include "trms/controller_config.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "spd_check.h"
#include "trms/errors.h"
#include "trms/io.h"
#include "trms/yaml_util.h"

namespace trms {

namespace {

const std::vector<std::string> kKeys = {"type", "delta", "Q",     "R",           "mu",
                                        "gamma", "R_min", "R_max", "max_rescale", "u_min",
                                        "u_max", "rcond_min"};

// The SPD check of Q and R (and its eigensolver) compiles in spd_check.cc.
using control_detail::IsSpd;

template <int N>
std::string MatrixText(const Eigen::Matrix<double, N, N>& M) {
  std::ostringstream ss;
  const bool diagonal = (M - Eigen::Matrix<double, N, N>(M.diagonal().asDiagonal())).isZero(0.0);
  ss << "[";
  for (int i = 0; i < N; ++i) {
    if (diagonal) {
      ss << (i ? ", " : "") << FormatDouble(M(i, i));
      continue;
    }
    ss << (i ? ", " : "") << "[";
    for (int j = 0; j < N; ++j) ss << (j ? ", " : "") << FormatDouble(M(i, j));
    ss << "]";
  }
  ss << "]";
  return ss.str();
}

// N diagonal entries or an N x N matrix (N lists of N numbers).
template <int N>
Eigen::Matrix<double, N, N> ReadMatrix(const std::string& path, const YAML::Node& node,
                                       const std::string& key) {
  const std::string expected = "expected " + std::to_string(N) + " numbers (the diagonal) or a " +
                               std::to_string(N) + "x" + std::to_string(N) + " matrix (" +
                               std::to_string(N) + " lists of " + std::to_string(N) + " numbers)";
  if (!node.IsSequence() || node.size() != static_cast<size_t>(N)) {
    throw InputError(YamlWhere(path, node) + ": " + key + ": " + expected +
                     (node.IsSequence() ? ", got a list of " + std::to_string(node.size()) : ""));
  }
  Eigen::Matrix<double, N, N> M = Eigen::Matrix<double, N, N>::Zero();
  if (node[0].IsScalar()) {
    const std::vector<double> v = YamlNumbers(path, node, key);
    for (int i = 0; i < N; ++i) M(i, i) = v[static_cast<size_t>(i)];
    return M;
  }
  for (int i = 0; i < N; ++i) {
    const YAML::Node row = node[i];
    const std::string rkey = key + "[" + std::to_string(i) + "]";
    if (!row.IsSequence() || row.size() != static_cast<size_t>(N)) {
      throw InputError(YamlWhere(path, row) + ": " + rkey + ": " + expected);
    }
    const std::vector<double> v = YamlNumbers(path, row, rkey);
    for (int j = 0; j < N; ++j) M(i, j) = v[static_cast<size_t>(j)];
  }
  return M;
}

InputVector ReadInputVector(const std::string& path, const YAML::Node& node,
                            const std::string& key) {
  if (!node.IsSequence() || node.size() != kNu) {
    throw InputError(YamlWhere(path, node) + ": " + key +
                     ": expected a list of 2 numbers [tau_m, tau_t] in N m (or [u_m, u_t] in V "
                     "for a voltage-input model)");
  }
  const std::vector<double> v = YamlNumbers(path, node, key);
  return InputVector(v[0], v[1]);
}

// The estimator's domain; the reason (naming estimator.KEY) or "".
std::string EstimatorInvalid(const EstimatorConfig& e) {
  if (e.measured.empty() || e.measured.size() > static_cast<size_t>(kNx)) {
    return "estimator.measured: expected 1 to 6 state names, got " +
           std::to_string(e.measured.size());
  }
  std::set<int> seen;
  for (int i : e.measured) {
    if (i < 0 || i >= kNx) return "estimator.measured: state index " + std::to_string(i) + " out of range";
    if (!seen.insert(i).second) {
      return std::string("estimator.measured: ") + StateName(i) + " listed twice";
    }
  }
  for (int i = 0; i < kNz; ++i) {
    if (!(e.process_noise(i) >= 0 && e.process_noise(i) <= 1e6)) {
      return std::string("estimator.process_noise.") + AugmentedStateName(i) + " = " +
             FormatDouble(e.process_noise(i)) + ": must be in [0, 1e6]";
    }
    if (!(e.initial_std(i) >= 0 && e.initial_std(i) <= 1e6)) {
      return std::string("estimator.initial_std.") + AugmentedStateName(i) + " = " +
             FormatDouble(e.initial_std(i)) + ": must be in [0, 1e6]";
    }
  }
  for (int i : e.measured) {
    // > 0: the filter's update divides by P_ii + r^2.
    if (!(e.measurement_noise(i) > 0 && e.measurement_noise(i) <= 1e6)) {
      return std::string("estimator.measurement_noise.") + StateName(i) + " = " +
             FormatDouble(e.measurement_noise(i)) + ": must be in (0, 1e6]";
    }
    if (!(e.quantization_step(i) >= 0 && e.quantization_step(i) <= 1e6)) {
      return std::string("estimator.quantization.step.") + StateName(i) + " = " +
             FormatDouble(e.quantization_step(i)) + ": must be in [0, 1e6]";
    }
  }
  for (int j = 0; j < kNd; ++j) {
    const double w = e.disturbance_rate_noise(j);
    if (!(w >= 0 && w <= 1e6)) {
      return std::string("estimator.disturbance_rate_noise.") + DisturbanceName(j) + " = " +
             FormatDouble(w) + ": must be in [0, 1e6]";
    }
    if (w != 0 && e.disturbance_model != DisturbanceModel::kIntegratedRandomWalk) {
      return std::string("estimator.disturbance_rate_noise.") + DisturbanceName(j) + " = " +
             FormatDouble(w) + ": only with disturbance_model: integrated_random_walk";
    }
  }
  return "";
}

int StateIndexOf(const std::string& name, int n) {
  for (int i = 0; i < n; ++i) {
    if (name == AugmentedStateName(i)) return i;
  }
  return -1;
}

// {name: number, ...} over the first n augmented states into v; `required`
// names must all be present.
void ReadNamedNumbers(const std::string& path, const YAML::Node& node, const std::string& key,
                      int n, const std::vector<int>& required, Eigen::Matrix<double, kNz, 1>* v) {
  if (!node.IsMap()) {
    throw InputError(YamlWhere(path, node) + ": " + key +
                     ": expected a map of state name -> number, e.g. {alpha_v: 0.001}");
  }
  std::set<int> seen;
  for (const auto& kv : node) {
    const std::string name = kv.first.as<std::string>();
    const int i = StateIndexOf(name, n);
    if (i < 0) {
      std::string allowed;
      for (int j = 0; j < n; ++j) allowed += (j ? ", " : "") + std::string(AugmentedStateName(j));
      throw InputError(YamlWhere(path, kv.first) + ": " + key + ": unknown channel '" + name +
                       "' (allowed: " + allowed + ")");
    }
    if (!seen.insert(i).second) {
      throw InputError(YamlWhere(path, kv.first) + ": " + key + ": duplicate key '" + name + "'");
    }
    (*v)(i) = YamlNumber(path, kv.second, key + "." + name);
  }
  std::string missing;
  for (int i : required) {
    if (!seen.count(i)) missing += (missing.empty() ? "" : ", ") + std::string(AugmentedStateName(i));
  }
  if (!missing.empty()) throw InputError(YamlWhere(path, node) + ": " + key + ": missing " + missing);
}

// estimator.quantization: {counts_per_rev: N} (a step of 2 pi / N on the
// measured angles) or {step: {CHANNEL: size}} (measured channels only).
void ReadEstimatorQuantization(const std::string& path, const YAML::Node& q, EstimatorConfig* e) {
  if (!q.IsMap()) {
    throw InputError(YamlWhere(path, q) +
                     ": estimator.quantization: expected a map {counts_per_rev: N} or {step: {...}}");
  }
  YamlRejectUnknownKeys(path, q, {"counts_per_rev", "step"}, "estimator.quantization");
  if (q["counts_per_rev"] && q["step"]) {
    throw InputError(YamlWhere(path, q) +
                     ": estimator.quantization: give counts_per_rev or step, not both");
  }
  if (const YAML::Node cpr = q["counts_per_rev"]) {
    const double n = YamlNumber(path, cpr, "estimator.quantization.counts_per_rev");
    if (!(n >= 1 && n <= 1e9 && n == std::floor(n))) {
      throw InputError(YamlWhere(path, cpr) + ": estimator.quantization.counts_per_rev = " +
                       FormatDouble(n) + ": must be an integer in [1, 1e9]");
    }
    bool any = false;
    for (int i : e->measured) {
      if (i != kAlphaV && i != kAlphaH) continue;
      e->quantization_step(i) = 2.0 * 3.141592653589793 / n;
      any = true;
    }
    if (!any) {
      throw InputError(YamlWhere(path, cpr) +
                       ": estimator.quantization.counts_per_rev: no angle (alpha_v, alpha_h) is "
                       "measured; give step: {CHANNEL: size}");
    }
  }
  if (const YAML::Node st = q["step"]) {
    Eigen::Matrix<double, kNz, 1> v = Eigen::Matrix<double, kNz, 1>::Zero();
    ReadNamedNumbers(path, st, "estimator.quantization.step", kNx, {}, &v);
    for (int i = 0; i < kNx; ++i) {
      if (v(i) != 0 && std::find(e->measured.begin(), e->measured.end(), i) == e->measured.end()) {
        throw InputError(YamlWhere(path, st) + ": estimator.quantization.step." + StateName(i) +
                         ": not a measured channel");
      }
    }
    e->quantization_step = v.head<kNx>();
  }
}

// estimator.disturbance_model: random_walk | integrated_random_walk, and
// estimator.disturbance_rate_noise: {d_v: .., d_h: ..} (the latter only with
// the integrated random walk).
void ReadEstimatorDisturbanceModel(const std::string& path, const YAML::Node& node,
                                   EstimatorConfig* e) {
  if (const YAML::Node m = node["disturbance_model"]) {
    const std::string text = m.IsScalar() ? m.Scalar() : "";
    if (text == "random_walk") {
      e->disturbance_model = DisturbanceModel::kRandomWalk;
    } else if (text == "integrated_random_walk") {
      e->disturbance_model = DisturbanceModel::kIntegratedRandomWalk;
    } else {
      throw InputError(YamlWhere(path, m) + ": estimator.disturbance_model = '" + text +
                       "': unknown (allowed: random_walk, integrated_random_walk)");
    }
  }
  const YAML::Node w = node["disturbance_rate_noise"];
  if (!w) return;
  if (e->disturbance_model != DisturbanceModel::kIntegratedRandomWalk) {
    throw InputError(YamlWhere(path, w) +
                     ": estimator.disturbance_rate_noise: only with disturbance_model: "
                     "integrated_random_walk");
  }
  if (!w.IsMap()) {
    throw InputError(YamlWhere(path, w) +
                     ": estimator.disturbance_rate_noise: expected a map {d_v: .., d_h: ..}");
  }
  YamlRejectUnknownKeys(path, w, {"d_v", "d_h"}, "estimator.disturbance_rate_noise");
  for (int j = 0; j < kNd; ++j) {
    const std::string name = DisturbanceName(j);
    if (const YAML::Node v = w[name]) {
      const double x = YamlNumber(path, v, "estimator.disturbance_rate_noise." + name);
      if (!(x >= 0 && x <= 1e6)) {
        throw InputError(YamlWhere(path, v) + ": estimator.disturbance_rate_noise." + name + " = " +
                         FormatDouble(x) + ": must be in [0, 1e6]");
      }
      e->disturbance_rate_noise(j) = x;
    }
  }
}

EstimatorConfig ReadEstimator(const std::string& path, const YAML::Node& node) {
  EstimatorConfig e;
  if (!node.IsMap()) throw InputError(YamlWhere(path, node) + ": estimator: expected a map");
  YamlRejectUnknownKeys(path, node,
                        {"type", "measured", "process_noise", "measurement_noise", "initial_std",
                         "quantization", "disturbance_model", "disturbance_rate_noise"},
                        "estimator");
  const YAML::Node type = node["type"];
  const std::string text = type && type.IsScalar() ? type.Scalar() : "";
  if (text == "none") return e;
  if (text != "ekf") {
    throw InputError(YamlWhere(path, type ? type : node) + ": estimator.type = '" + text +
                     "': unknown (allowed: none, ekf)");
  }
  e.type = EstimatorType::kEkf;
  std::string missing;
  for (const char* k : {"measured", "process_noise", "measurement_noise"}) {
    if (!node[k]) missing += (missing.empty() ? "" : ", ") + std::string(k);
  }
  if (!missing.empty()) throw InputError(YamlWhere(path, node) + ": estimator: missing keys: " + missing);
  const YAML::Node measured = node["measured"];
  if (!measured.IsSequence()) {
    throw InputError(YamlWhere(path, measured) +
                     ": estimator.measured: expected a list of state names, e.g. [alpha_v, alpha_h]");
  }
  for (const auto& m : measured) {
    const std::string name = m.IsScalar() ? m.Scalar() : "";
    const int i = StateIndexOf(name, kNx);
    if (i < 0) {
      throw InputError(YamlWhere(path, m) + ": estimator.measured: unknown channel '" + name +
                       "' (allowed: alpha_v, alpha_h, dalpha_v, dalpha_h, omega_m, omega_t)");
    }
    e.measured.push_back(i);
  }
  std::vector<int> all_states;
  for (int i = 0; i < kNx; ++i) all_states.push_back(i);
  ReadNamedNumbers(path, node["process_noise"], "estimator.process_noise", kNz, all_states,
                   &e.process_noise);
  Eigen::Matrix<double, kNz, 1> r = Eigen::Matrix<double, kNz, 1>::Zero();
  ReadNamedNumbers(path, node["measurement_noise"], "estimator.measurement_noise", kNx, e.measured,
                   &r);
  for (int i = 0; i < kNx; ++i) {
    if (r(i) != 0 && std::find(e.measured.begin(), e.measured.end(), i) == e.measured.end()) {
      throw InputError(YamlWhere(path, node["measurement_noise"]) + ": estimator.measurement_noise." +
                       StateName(i) + ": not a measured channel");
    }
  }
  e.measurement_noise = r.head<kNx>();
  if (node["initial_std"]) {
    ReadNamedNumbers(path, node["initial_std"], "estimator.initial_std", kNz, {}, &e.initial_std);
  }
  if (const YAML::Node q = node["quantization"]) ReadEstimatorQuantization(path, q, &e);
  ReadEstimatorDisturbanceModel(path, node, &e);
  const std::string why = EstimatorInvalid(e);
  if (!why.empty()) throw InputError(YamlWhere(path, node) + ": " + why);
  return e;
}

std::string NamedNumbersText(const Eigen::Matrix<double, kNz, 1>& v, const std::vector<int>& idx) {
  std::string out = "{";
  for (size_t j = 0; j < idx.size(); ++j) {
    out += (j ? ", " : "") + std::string(AugmentedStateName(idx[j])) + ": " + FormatDouble(v(idx[j]));
  }
  return out + "}";
}

// The domain checks shared by IsValid and the loader. Returns the key that
// fails (empty when valid) and the reason in *why.
std::string FirstInvalid(const ControllerConfig& c, std::string* why) {
  std::string spd;
  if (!(std::isfinite(c.delta) && c.delta > 0)) {
    *why = "delta = " + FormatDouble(c.delta) + ": must be > 0 [s]";
    return "delta";
  }
  if (!c.Q.allFinite() || !IsSpd<kNx>(c.Q, &spd)) {
    *why = "Q = " + MatrixText<kNx>(c.Q) + ": must be symmetric positive definite; it is " +
           (c.Q.allFinite() ? spd : "not finite");
    return "Q";
  }
  if (!c.R.allFinite() || !IsSpd<kNu>(c.R, &spd)) {
    *why = "R = " + MatrixText<kNu>(c.R) + ": must be symmetric positive definite; it is " +
           (c.R.allFinite() ? spd : "not finite");
    return "R";
  }
  if (!(c.mu > 0 && c.mu < 1)) {
    *why = "mu = " + FormatDouble(c.mu) + ": must be in (0, 1)";
    return "mu";
  }
  if (!(c.gamma > 1 && std::isfinite(c.gamma))) {
    *why = "gamma = " + FormatDouble(c.gamma) + ": must be > 1";
    return "gamma";
  }
  if (!(c.R_min > 0 && c.R_min <= 1)) {
    *why = "R_min = " + FormatDouble(c.R_min) +
           ": must be in (0, 1] (a bound on the scale factor s of R = s R0, s = 1 at the start)";
    return "R_min";
  }
  if (!(c.R_max >= 1 && std::isfinite(c.R_max))) {
    *why = "R_max = " + FormatDouble(c.R_max) +
           ": must be finite and >= 1 (a bound on the scale factor s of R = s R0, s = 1 at the "
           "start)";
    return "R_max";
  }
  if (!(c.max_rescale >= 0 && c.max_rescale <= 1000)) {
    *why = "max_rescale = " + std::to_string(c.max_rescale) + ": must be an integer in [0, 1000]";
    return "max_rescale";
  }
  for (int i = 0; i < kNu; ++i) {
    if (!(std::isfinite(c.u_min(i)) && std::isfinite(c.u_max(i)) && c.u_min(i) < c.u_max(i))) {
      *why = std::string("u_min = [") + FormatDouble(c.u_min(0)) + ", " + FormatDouble(c.u_min(1)) +
             "], u_max = [" + FormatDouble(c.u_max(0)) + ", " + FormatDouble(c.u_max(1)) +
             "]: needs u_min < u_max for " + InputName(i) + " (" +
             InputName(InputKind::kVoltage, i) + ")";
      return "u_max";
    }
  }
  if (!(c.c_hat_filter >= 0 && c.c_hat_filter <= 1e3)) {
    *why = "c_hat_filter = " + FormatDouble(c.c_hat_filter) + ": must be in [0, 1000] s";
    return "c_hat_filter";
  }
  if (!(c.reference_filter >= 0 && c.reference_filter <= 1e3)) {
    *why = "reference_filter = " + FormatDouble(c.reference_filter) + ": must be in [0, 1000] s";
    return "reference_filter";
  }
  if (!(c.rcond_min >= 0 && c.rcond_min < 1)) {
    *why = "rcond_min = " + FormatDouble(c.rcond_min) + ": must be in [0, 1)";
    return "rcond_min";
  }
  if (c.estimator.enabled()) {
    const std::string e = EstimatorInvalid(c.estimator);
    if (!e.empty()) {
      *why = e;
      return "estimator";
    }
  }
  return "";
}

}  // namespace

const char* ReferenceModeName(ReferenceMode m) {
  switch (m) {
    case ReferenceMode::kPaper: return "paper";
    case ReferenceMode::kTrajectory: return "trajectory";
  }
  return "unknown";
}

const char* EstimatorTypeName(EstimatorType t) {
  switch (t) {
    case EstimatorType::kNone: return "none";
    case EstimatorType::kEkf: return "ekf";
  }
  return "unknown";
}

const char* DisturbanceModelName(DisturbanceModel m) {
  switch (m) {
    case DisturbanceModel::kRandomWalk: return "random_walk";
    case DisturbanceModel::kIntegratedRandomWalk: return "integrated_random_walk";
  }
  return "unknown";
}

const char* AugmentedStateName(int i) {
  TRMS_DEMAND(i >= 0 && i < kNz);
  return i < kNx ? StateName(i) : DisturbanceName(i - kNx);
}

const char* ControllerTypeName(ControllerType t) {
  switch (t) {
    case ControllerType::kRhLqr: return "rh_lqr";
    case ControllerType::kLqrHover: return "lqr_hover";
  }
  return "unknown";
}

bool ControllerConfig::IsValid(std::string* why) const {
  std::string reason;
  const bool ok = FirstInvalid(*this, &reason).empty();
  if (!ok && why) *why = reason;
  return ok;
}

ControllerConfig DefaultControllerConfig() {
  ControllerConfig c;
  c.type = ControllerType::kRhLqr;
  c.delta = 0.01;
  c.Q.setZero();
  c.Q.diagonal() << 30, 30, 3, 3, 1e-8, 1e-8;
  c.R.setZero();
  c.R.diagonal() << 10, 10;
  c.mu = 0.9;
  c.gamma = 2;
  c.R_min = 1;
  c.R_max = 10;
  c.max_rescale = 10;
  c.u_min = InputVector(-0.03, -0.01);
  c.u_max = InputVector(0.03, 0.01);
  c.rcond_min = 1e-9;
  c.c_hat_filter = 0.1;
  c.reference_mode = ReferenceMode::kTrajectory;
  c.reference_filter = 0.2;
  return c;
}

ControllerConfig LoadControllerConfig(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  if (!root.IsMap()) throw InputError(path + ": expected a map of controller settings");
  // `tuning` (optional) holds trms tune's search bounds (tuning.h,
  // LoadTuningBounds); the controller itself does not use it.
  std::vector<std::string> allowed = kKeys;
  allowed.push_back("tuning");
  allowed.push_back("c_hat_filter");
  allowed.push_back("reference_mode");
  allowed.push_back("reference_filter");
  allowed.push_back("estimator");
  YamlRejectUnknownKeys(path, root, allowed, "controller");
  std::set<std::string> seen;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (!seen.insert(key).second) {
      throw InputError(YamlWhere(path, kv.first) + ": duplicate key '" + key + "'");
    }
  }
  std::string missing;
  for (const auto& k : kKeys) {
    if (!seen.count(k)) missing += (missing.empty() ? "" : ", ") + k;
  }
  if (!missing.empty()) throw InputError(path + ": missing keys: " + missing);

  ControllerConfig c;
  const YAML::Node type = root["type"];
  const std::string type_text = type.IsScalar() ? type.Scalar() : "";
  if (type_text == "rh_lqr") {
    c.type = ControllerType::kRhLqr;
  } else if (type_text == "lqr_hover") {
    c.type = ControllerType::kLqrHover;
  } else {
    throw InputError(YamlWhere(path, type) + ": type = '" + type_text +
                     "': unknown controller type (allowed: rh_lqr, lqr_hover)");
  }
  c.delta = YamlNumber(path, root["delta"], "delta");
  c.Q = ReadMatrix<kNx>(path, root["Q"], "Q");
  c.R = ReadMatrix<kNu>(path, root["R"], "R");
  c.mu = YamlNumber(path, root["mu"], "mu");
  c.gamma = YamlNumber(path, root["gamma"], "gamma");
  c.R_min = YamlNumber(path, root["R_min"], "R_min");
  c.R_max = YamlNumber(path, root["R_max"], "R_max");
  const double rescale = YamlNumber(path, root["max_rescale"], "max_rescale");
  if (!(rescale == std::floor(rescale) && rescale >= 0 && rescale <= 1000)) {
    throw InputError(YamlWhere(path, root["max_rescale"]) + ": max_rescale = " +
                     FormatDouble(rescale) + ": must be an integer in [0, 1000]");
  }
  c.max_rescale = static_cast<int>(rescale);
  c.u_min = ReadInputVector(path, root["u_min"], "u_min");
  c.u_max = ReadInputVector(path, root["u_max"], "u_max");
  c.rcond_min = YamlNumber(path, root["rcond_min"], "rcond_min");
  if (root["c_hat_filter"]) c.c_hat_filter = YamlNumber(path, root["c_hat_filter"], "c_hat_filter");
  if (const YAML::Node mode = root["reference_mode"]) {
    const std::string text = mode.IsScalar() ? mode.Scalar() : "";
    if (text == "paper") {
      c.reference_mode = ReferenceMode::kPaper;
    } else if (text == "trajectory") {
      c.reference_mode = ReferenceMode::kTrajectory;
    } else {
      throw InputError(YamlWhere(path, mode) + ": reference_mode = '" + text +
                       "': unknown (allowed: paper, trajectory)");
    }
  }
  if (root["reference_filter"]) {
    c.reference_filter = YamlNumber(path, root["reference_filter"], "reference_filter");
  }

  if (const YAML::Node est = root["estimator"]) c.estimator = ReadEstimator(path, est);

  std::string why;
  const std::string bad = FirstInvalid(c, &why);
  if (!bad.empty()) throw InputError(YamlWhere(path, root[bad]) + ": " + why);
  // Exactly symmetric from here on (the check allowed 1e-12 relative).
  // Halves first: (R + R')/2 overflows for entries above 9e307.
  c.Q = (0.5 * c.Q + 0.5 * c.Q.transpose()).eval();
  c.R = (0.5 * c.R + 0.5 * c.R.transpose()).eval();
  return c;
}

void SaveControllerConfig(const std::string& path, const ControllerConfig& c,
                          const std::vector<std::string>& header) {
  std::string why;
  TRMS_DEMAND_MSG(c.IsValid(&why), why);
  std::ostringstream out;
  for (const auto& line : header) out << "# " << line << "\n";
  out << "# trms controller (schema: control/include/trms/controller_config.h).\n";
  out << "type:        " << ControllerTypeName(c.type) << "\n";
  out << "delta:       " << FormatDouble(c.delta) << "   # sample time [s]\n";
  out << "Q:           " << MatrixText<kNx>(c.Q)
      << "   # state weight (alpha_v, alpha_h, dalpha_v, dalpha_h, omega_m, omega_t)\n";
  out << "R:           " << MatrixText<kNu>(c.R) << "   # initial input weight R0 (tau_m, tau_t)\n";
  out << "mu:          " << FormatDouble(c.mu) << "   # R := mu R every sample (step 8)\n";
  out << "gamma:       " << FormatDouble(c.gamma) << "   # R := gamma R while u is outside U (step 6)\n";
  out << "R_min:       " << FormatDouble(c.R_min) << "   # lower bound of s in R = s R0\n";
  out << "R_max:       " << FormatDouble(c.R_max) << "   # upper bound of s in R = s R0\n";
  out << "max_rescale: " << c.max_rescale << "   # step-6 repetitions per sample, at most\n";
  out << "u_min:       [" << FormatDouble(c.u_min(0)) << ", " << FormatDouble(c.u_min(1))
      << "]   # [N m] ([V] for a voltage-input model)\n";
  out << "u_max:       [" << FormatDouble(c.u_max(0)) << ", " << FormatDouble(c.u_max(1))
      << "]   # [N m] ([V] for a voltage-input model)\n";
  out << "rcond_min:   " << FormatDouble(c.rcond_min)
      << "   # F singular below this reciprocal condition number (step 3)\n";
  if (c.c_hat_filter > 0) {
    out << "c_hat_filter: " << FormatDouble(c.c_hat_filter)
        << "   # [s] low-pass time constant on c^ (0: docs/model.md's c^)\n";
  }
  out << "reference_mode: " << ReferenceModeName(c.reference_mode)
      << "   # step 4's target: paper (static equilibrium) or trajectory\n";
  if (c.reference_filter > 0) {
    out << "reference_filter: " << FormatDouble(c.reference_filter)
        << "   # [s] prefilter time constant of the reference's jumps (trajectory mode)\n";
  }
  if (c.estimator.enabled()) {
    const EstimatorConfig& e = c.estimator;
    std::vector<int> all, measured = e.measured;
    for (int i = 0; i < kNz; ++i) all.push_back(i);
    Eigen::Matrix<double, kNz, 1> r = Eigen::Matrix<double, kNz, 1>::Zero();
    r.head<kNx>() = e.measurement_noise;
    out << "estimator:   # state estimator (control/include/trms/estimator.h)\n";
    out << "  type: " << EstimatorTypeName(e.type) << "\n";
    out << "  measured: [";
    for (size_t j = 0; j < measured.size(); ++j) out << (j ? ", " : "") << StateName(measured[j]);
    out << "]\n";
    out << "  process_noise: " << NamedNumbersText(e.process_noise, all)
        << "   # std dev per sqrt(s)\n";
    out << "  measurement_noise: " << NamedNumbersText(r, measured) << "   # std dev\n";
    out << "  initial_std: " << NamedNumbersText(e.initial_std, all) << "\n";
    if ((e.quantization_step.array() > 0).any()) {
      Eigen::Matrix<double, kNz, 1> q = Eigen::Matrix<double, kNz, 1>::Zero();
      q.head<kNx>() = e.quantization_step;
      std::vector<int> quantized;
      for (int i : measured) {
        if (q(i) > 0) quantized.push_back(i);
      }
      out << "  quantization: {step: " << NamedNumbersText(q, quantized) << "}   # [rad]\n";
    }
    if (e.disturbance_model != DisturbanceModel::kRandomWalk) {
      out << "  disturbance_model: " << DisturbanceModelName(e.disturbance_model) << "\n";
      out << "  disturbance_rate_noise: {";
      for (int j = 0; j < kNd; ++j) {
        out << (j ? ", " : "") << DisturbanceName(j) << ": "
            << FormatDouble(e.disturbance_rate_noise(j));
      }
      out << "}   # [N m/s/sqrt(s)]\n";
    }
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace trms

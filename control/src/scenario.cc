#include "trms/scenario.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "trms/errors.h"
#include "trms/excitation.h"
#include "trms/io.h"
#include "trms/yaml_util.h"

namespace trms {

namespace {

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// Throws when a key of `required` is missing from the map `node`.
void RequireKeys(const std::string& path, const YAML::Node& node,
                 const std::vector<std::string>& required, const std::string& where) {
  std::vector<std::string> missing;
  for (const auto& k : required) {
    if (!node[k]) missing.push_back(k);
  }
  if (!missing.empty()) {
    throw InputError(YamlWhere(path, node) + ": " + where + ": missing keys: " + Join(missing));
  }
}

void RejectDuplicateKeys(const std::string& path, const YAML::Node& map, const std::string& where) {
  std::set<std::string> seen;
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (!seen.insert(key).second) {
      throw InputError(YamlWhere(path, kv.first) + ": " + where + ": duplicate key '" + key + "'");
    }
  }
}

// A map with exactly the keys `allowed` of which `required` must be present.
void CheckMap(const std::string& path, const YAML::Node& node, const std::vector<std::string>& allowed,
              const std::vector<std::string>& required, const std::string& where) {
  if (!node.IsMap()) throw InputError(YamlWhere(path, node) + ": " + where + ": expected a map");
  YamlRejectUnknownKeys(path, node, allowed, where);
  RejectDuplicateKeys(path, node, where);
  RequireKeys(path, node, required, where);
}

std::string Scalar(const std::string& path, const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) throw InputError(YamlWhere(path, node) + ": " + key + ": expected a string");
  return node.Scalar();
}

std::string ResolveRelative(const std::string& scenario_path, const std::string& file) {
  namespace fs = std::filesystem;
  const fs::path p(file);
  if (p.is_absolute()) return p.lexically_normal().string();
  return (fs::path(scenario_path).parent_path() / p).lexically_normal().string();
}

// A csv table with the header t,value (see signal.h).
void ReadCsvTable(const std::string& where, const std::string& file, SignalTerm* term) {
  std::string text;
  try {
    text = ReadFile(file);
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  ParseSignalCsvTable(text, file, term);
}

SignalTerm ParseTerm(const std::string& path, const YAML::Node& node, const std::string& key) {
  if (!node.IsMap() || !node["type"]) {
    throw InputError(YamlWhere(path, node) + ": " + key +
                     ": expected a map with a 'type' (constant, step, sine, square, pulse, csv)");
  }
  const std::string type = Scalar(path, node["type"], key + ".type");
  SignalTerm term;
  auto num = [&](const char* k) { return YamlNumber(path, node[k], key + "." + k); };
  auto opt = [&](const char* k) { return node[k] ? num(k) : 0.0; };
  auto positive = [&](const char* k, double v) {
    if (!(v > 0)) {
      throw InputError(YamlWhere(path, node[k]) + ": " + key + "." + k + " = " + FormatDouble(v) +
                       ": must be > 0 [s]");
    }
    return v;
  };
  const std::string where = key + " (" + type + ")";
  if (type == "constant") {
    CheckMap(path, node, {"type", "value"}, {"value"}, where);
    term.type = SignalTermType::kConstant;
    term.value = num("value");
  } else if (type == "step") {
    CheckMap(path, node, {"type", "amplitude", "time"}, {"amplitude", "time"}, where);
    term.type = SignalTermType::kStep;
    term.amplitude = num("amplitude");
    term.time = num("time");
  } else if (type == "sine" || type == "square") {
    CheckMap(path, node, {"type", "amplitude", "period", "phase", "offset"}, {"amplitude", "period"},
             where);
    term.type = type == "sine" ? SignalTermType::kSine : SignalTermType::kSquare;
    term.amplitude = num("amplitude");
    term.period = positive("period", num("period"));
    term.phase = opt("phase");
    term.offset = opt("offset");
  } else if (type == "pulse") {
    CheckMap(path, node, {"type", "amplitude", "start", "width"}, {"amplitude", "start", "width"},
             where);
    term.type = SignalTermType::kPulse;
    term.amplitude = num("amplitude");
    term.start = num("start");
    term.width = positive("width", num("width"));
  } else if (type == "csv") {
    CheckMap(path, node, {"type", "file", "interpolation"}, {"file"}, where);
    term.type = SignalTermType::kCsv;
    term.file = ResolveRelative(path, Scalar(path, node["file"], key + ".file"));
    if (node["interpolation"]) {
      const std::string how = Scalar(path, node["interpolation"], key + ".interpolation");
      if (how != "linear" && how != "zoh") {
        throw InputError(YamlWhere(path, node["interpolation"]) + ": " + key +
                         ".interpolation = '" + how + "': expected linear or zoh");
      }
      term.linear = how == "linear";
    }
    ReadCsvTable(YamlWhere(path, node["file"]) + ": " + key + ".file", term.file, &term);
  } else {
    throw InputError(YamlWhere(path, node["type"]) + ": " + key + ".type = '" + type +
                     "': unknown signal term (allowed: constant, step, sine, square, pulse, csv)");
  }
  return term;
}

Signal ParseSignal(const std::string& path, const YAML::Node& node, const std::string& key) {
  if (node.IsScalar()) {
    SignalTerm term;
    term.type = SignalTermType::kConstant;
    term.value = YamlNumber(path, node, key);
    return Signal({term});
  }
  if (!node.IsSequence()) {
    throw InputError(YamlWhere(path, node) + ": " + key +
                     ": expected a list of signal terms or a number");
  }
  std::vector<SignalTerm> terms;
  for (size_t i = 0; i < node.size(); ++i) {
    terms.push_back(ParseTerm(path, node[i], key + "[" + std::to_string(i) + "]"));
  }
  return Signal(std::move(terms));
}

}  // namespace

OutputVector Scenario::Reference(double t) const {
  return OutputVector(reference[0](t), reference[1](t));
}

ReferenceSample Scenario::ReferenceTrajectory(double t, double tau) const {
  ReferenceSample r;
  for (int i = 0; i < kNy; ++i) {
    double o[3];
    reference[i].Eval(t, tau, o);
    r.w(i) = o[0];
    r.w_dot(i) = o[1];
    r.w_ddot(i) = o[2];
  }
  return r;
}

DisturbanceVector Scenario::Disturbance(double t) const {
  return DisturbanceVector(disturbance[0](t), disturbance[1](t));
}

StateVector Scenario::InitialState(const Parameters& p) const {
  switch (x0_kind) {
    case InitialStateKind::kExplicit:
      return x0;
    case InitialStateKind::kRest:
      return RestState(p);
    case InitialStateKind::kHover: {
      const Equilibrium eq = ComputeEquilibrium(p, 0, 0);
      if (!eq.converged) {
        throw InputError(source + ": x0 = hover: the plant has no hover equilibrium (residual " +
                         FormatDouble(eq.residual) + ")");
      }
      return eq.x;
    }
  }
  return x0;
}

Parameters Scenario::PlantFrom(const Parameters& base) const {
  if (plant_scale.empty()) return base;
  Parameters p = base;
  for (const auto& [index, factor] : plant_scale) p[index] *= factor;
  const std::vector<std::string> problems = ValidateParameters(p);
  if (!problems.empty()) {
    throw InputError(plant_scale_where + ": plant_scale gives an invalid plant: " + problems[0]);
  }
  return p;
}

namespace {

int ChannelIndex(const std::string& path, const YAML::Node& node, const std::string& key) {
  const std::string name = node.IsScalar() ? node.Scalar() : "";
  for (int i = 0; i < kNx; ++i) {
    if (name == StateName(i)) return i;
  }
  throw InputError(YamlWhere(path, node) + ": " + key + ": unknown channel '" + name +
                   "' (allowed: alpha_v, alpha_h, dalpha_v, dalpha_h, omega_m, omega_t)");
}

// {channel: number >= 0} over the measured channels into v.
void ReadChannelNumbers(const std::string& path, const YAML::Node& node, const std::string& key,
                        const std::vector<int>& channels, StateVector* v) {
  if (!node.IsMap()) throw InputError(YamlWhere(path, node) + ": " + key + ": expected a map");
  RejectDuplicateKeys(path, node, key);
  for (const auto& kv : node) {
    const int i = ChannelIndex(path, kv.first, key);
    if (std::find(channels.begin(), channels.end(), i) == channels.end()) {
      throw InputError(YamlWhere(path, kv.first) + ": " + key + "." + StateName(i) +
                       ": not one of measurement.channels");
    }
    const std::string k = key + "." + StateName(i);
    const double x = YamlNumber(path, kv.second, k);
    if (!(x >= 0)) throw InputError(YamlWhere(path, kv.second) + ": " + k + " = " + FormatDouble(x) + ": must be >= 0");
    (*v)(i) = x;
  }
}

MeasurementModel ParseMeasurement(const std::string& path, const YAML::Node& m) {
  MeasurementModel out;
  out.enabled = true;
  out.where = YamlWhere(path, m);
  CheckMap(path, m, {"channels", "noise", "quantization"}, {"channels"}, "measurement");
  const YAML::Node ch = m["channels"];
  if (!ch.IsSequence() || ch.size() == 0 || ch.size() > static_cast<size_t>(kNx)) {
    throw InputError(YamlWhere(path, ch) +
                     ": measurement.channels: expected a list of 1 to 6 state names");
  }
  for (const auto& c : ch) {
    const int i = ChannelIndex(path, c, "measurement.channels");
    if (std::find(out.channels.begin(), out.channels.end(), i) != out.channels.end()) {
      throw InputError(YamlWhere(path, c) + ": measurement.channels: " + StateName(i) +
                       " listed twice");
    }
    out.channels.push_back(i);
  }
  if (const YAML::Node noise = m["noise"]) {
    CheckMap(path, noise, {"sigma", "seed"}, {"sigma"}, "measurement.noise");
    ReadChannelNumbers(path, noise["sigma"], "measurement.noise.sigma", out.channels, &out.sigma);
    if (noise["seed"]) {
      const double seed = YamlNumber(path, noise["seed"], "measurement.noise.seed");
      if (!(seed >= 0 && seed == std::floor(seed) && seed < 9.007199254740992e15)) {
        throw InputError(YamlWhere(path, noise["seed"]) + ": measurement.noise.seed = " +
                         FormatDouble(seed) + ": must be a non-negative integer");
      }
      out.seed = static_cast<uint64_t>(seed);
    }
  }
  if (const YAML::Node q = m["quantization"]) {
    CheckMap(path, q, {"counts_per_rev", "step"}, {}, "measurement.quantization");
    if (const YAML::Node cpr = q["counts_per_rev"]) {
      const double n = YamlNumber(path, cpr, "measurement.quantization.counts_per_rev");
      if (!(n >= 1 && n == std::floor(n) && n <= 1e9)) {
        throw InputError(YamlWhere(path, cpr) + ": measurement.quantization.counts_per_rev = " +
                         FormatDouble(n) + ": must be an integer in [1, 1e9]");
      }
      bool any_angle = false;
      for (int i : out.channels) {
        if (i == kAlphaV || i == kAlphaH) {
          out.step(i) = 2.0 * 3.141592653589793 / n;
          any_angle = true;
        }
      }
      if (!any_angle) {
        throw InputError(YamlWhere(path, cpr) +
                         ": measurement.quantization.counts_per_rev: no angle (alpha_v, alpha_h) "
                         "among measurement.channels");
      }
    }
    if (const YAML::Node st = q["step"]) {
      ReadChannelNumbers(path, st, "measurement.quantization.step", out.channels, &out.step);
    }
  }
  return out;
}

}  // namespace

Scenario LoadScenario(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  if (!root.IsMap()) throw InputError(path + ": expected a map (name, duration, x0, ...)");
  CheckMap(path, root,
           {"name", "duration", "x0", "reference", "disturbance", "transient", "noise", "plant",
            "plant_scale", "thresholds", "measurement"},
           {"name", "duration", "x0", "reference", "disturbance", "transient"}, "scenario");
  Scenario s;
  s.source = path;

  s.name = Scalar(path, root["name"], "name");
  const bool name_ok =
      !s.name.empty() && std::all_of(s.name.begin(), s.name.end(), [](char ch) {
        return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.';
      });
  if (!name_ok) {
    throw InputError(YamlWhere(path, root["name"]) + ": name = '" + s.name +
                     "': use letters, digits, '_', '-' and '.' only (it names output files)");
  }

  s.duration = YamlNumber(path, root["duration"], "duration");
  if (!(s.duration > 0)) {
    throw InputError(YamlWhere(path, root["duration"]) + ": duration = " + FormatDouble(s.duration) +
                     ": must be > 0 [s]");
  }
  s.transient = YamlNumber(path, root["transient"], "transient");
  if (!(s.transient >= 0 && s.transient < s.duration)) {
    throw InputError(YamlWhere(path, root["transient"]) + ": transient = " +
                     FormatDouble(s.transient) + ": must be in [0, duration = " +
                     FormatDouble(s.duration) + ") [s]");
  }

  const YAML::Node x0 = root["x0"];
  if (x0.IsScalar() && (x0.Scalar() == "hover" || x0.Scalar() == "rest")) {
    s.x0_kind = x0.Scalar() == "hover" ? InitialStateKind::kHover : InitialStateKind::kRest;
  } else if (x0.IsSequence() && x0.size() == kNx) {
    const std::vector<double> v = YamlNumbers(path, x0, "x0");
    for (int i = 0; i < kNx; ++i) s.x0(i) = v[static_cast<size_t>(i)];
    s.x0_kind = InitialStateKind::kExplicit;
    if (!(std::abs(s.x0(kAlphaV)) < 1.5707963267948966)) {
      throw InputError(YamlWhere(path, x0) + ": x0 alpha_v = " + FormatDouble(s.x0(kAlphaV)) +
                       ": must be in (-pi/2, pi/2) rad");
    }
  } else {
    std::string got = x0.IsScalar() ? "'" + x0.Scalar() + "'" : "a list of " + std::to_string(x0.size());
    throw InputError(YamlWhere(path, x0) + ": x0 = " + got +
                     ": expected 6 numbers (alpha_v, alpha_h, dalpha_v, dalpha_h, omega_m, omega_t), "
                     "hover or rest");
  }

  const YAML::Node ref = root["reference"];
  CheckMap(path, ref, {"alpha_v", "alpha_h"}, {"alpha_v", "alpha_h"}, "reference");
  s.reference[0] = ParseSignal(path, ref["alpha_v"], "reference.alpha_v");
  s.reference[1] = ParseSignal(path, ref["alpha_h"], "reference.alpha_h");
  const YAML::Node dist = root["disturbance"];
  CheckMap(path, dist, {"d_v", "d_h"}, {"d_v", "d_h"}, "disturbance");
  s.disturbance[0] = ParseSignal(path, dist["d_v"], "disturbance.d_v");
  s.disturbance[1] = ParseSignal(path, dist["d_h"], "disturbance.d_h");

  if (const YAML::Node noise = root["noise"]) {
    CheckMap(path, noise, {"sigma", "seed"}, {"sigma"}, "noise");
    const YAML::Node sigma = noise["sigma"];
    if (sigma.IsSequence()) {
      if (sigma.size() != kNx) {
        throw InputError(YamlWhere(path, sigma) + ": noise.sigma: expected a number or 6 numbers, got " +
                         std::to_string(sigma.size()));
      }
      const std::vector<double> v = YamlNumbers(path, sigma, "noise.sigma");
      for (int i = 0; i < kNx; ++i) s.noise.sigma(i) = v[static_cast<size_t>(i)];
    } else {
      const double level = YamlNumber(path, sigma, "noise.sigma");
      for (int i = 0; i < kNx; ++i) s.noise.sigma(i) = level * NoiseScale(i);
    }
    if (!(s.noise.sigma.minCoeff() >= 0)) {
      throw InputError(YamlWhere(path, sigma) + ": noise.sigma: must be >= 0");
    }
    if (noise["seed"]) {
      const double seed = YamlNumber(path, noise["seed"], "noise.seed");
      if (!(seed >= 0 && seed == std::floor(seed) && seed < 9.007199254740992e15)) {
        throw InputError(YamlWhere(path, noise["seed"]) + ": noise.seed = " + FormatDouble(seed) +
                         ": must be a non-negative integer");
      }
      s.noise.seed = static_cast<uint64_t>(seed);
    }
    s.noise.enabled = s.noise.sigma.maxCoeff() > 0;
  }

  if (const YAML::Node m = root["measurement"]) {
    if (s.noise.enabled || root["noise"]) {
      throw InputError(YamlWhere(path, m) +
                       ": measurement: give the noise as measurement.noise, not also `noise`");
    }
    s.measurement = ParseMeasurement(path, m);
  }

  if (const YAML::Node plant = root["plant"]) {
    s.plant_path = ResolveRelative(path, Scalar(path, plant, "plant"));
    try {
      s.plant = LoadParameters(s.plant_path);
    } catch (const InputError& e) {
      throw InputError(YamlWhere(path, plant) + ": plant: " + e.what());
    }
  }

  if (const YAML::Node scale = root["plant_scale"]) {
    if (!scale.IsMap() || scale.size() == 0) {
      throw InputError(YamlWhere(path, scale) +
                       ": plant_scale: expected a map parameter -> factor (e.g. {kfv: 0.85})");
    }
    RejectDuplicateKeys(path, scale, "plant_scale");
    s.plant_scale_where = YamlWhere(path, scale);
    for (const auto& kv : scale) {
      const std::string name = kv.first.as<std::string>();
      const int index = ParameterIndexOf(name);
      if (index < 0) {
        throw InputError(YamlWhere(path, kv.first) + ": plant_scale: unknown parameter '" + name +
                         "' (the keys of data/params/table1.yaml)");
      }
      const double factor = YamlNumber(path, kv.second, "plant_scale." + name);
      if (!(factor > 0)) {
        throw InputError(YamlWhere(path, kv.second) + ": plant_scale." + name + " = " +
                         FormatDouble(factor) + ": must be > 0");
      }
      s.plant_scale.emplace_back(index, factor);
    }
    // The factors must give a valid plant at least for the file's own plant
    // (or Table I): a bad scale is reported here, not in the middle of a run.
    s.PlantFrom(s.plant ? *s.plant : NominalParameters());
  }

  if (const YAML::Node th = root["thresholds"]) {
    if (!th.IsMap()) {
      throw InputError(YamlWhere(path, th) +
                       ": thresholds: expected a map metric -> {channel: bound}");
    }
    RejectDuplicateKeys(path, th, "thresholds");
    for (const auto& metric : th) {
      const std::string m = metric.first.as<std::string>();
      const YAML::Node channels = metric.second;
      if (!channels.IsMap()) {
        throw InputError(YamlWhere(path, channels) + ": thresholds." + m +
                         ": expected a map channel -> bound");
      }
      RejectDuplicateKeys(path, channels, "thresholds." + m);
      for (const auto& ch : channels) {
        Threshold t;
        t.metric = m;
        t.channel = ch.first.as<std::string>();
        t.bound = YamlNumber(path, ch.second, "thresholds." + m + "." + t.channel);
        t.where = YamlWhere(path, ch.second);
        if (t.bound < 0) {  // every metric is >= 0: a negative bound can never pass
          throw InputError(t.where + ": thresholds." + m + "." + Printable(t.channel) + " = " +
                           FormatDouble(t.bound) + ": must be >= 0");
        }
        s.thresholds.push_back(t);
      }
    }
  }
  return s;
}

void CheckScenarioSteps(const Scenario& s, double delta, const std::string& controller_source) {
  const double steps = s.duration / delta;
  const std::string of_delta =
      "delta = " + FormatDouble(delta) + " s of " + controller_source;
  if (!(steps >= 1)) {
    throw InputError(s.source + ": duration = " + FormatDouble(s.duration) +
                     " s is shorter than one control step (" + of_delta + ")");
  }
  if (!((s.duration - s.transient) / delta >= 1)) {
    throw InputError(s.source + ": duration - transient = " +
                     FormatDouble(s.duration - s.transient) +
                     " s leaves less than one control step after the transient (" + of_delta +
                     "): no metric could be measured");
  }
  if (steps > kMaxClosedLoopSteps) {
    throw InputError(s.source + ": duration / delta = " + FormatDouble(s.duration) + " / " +
                     FormatDouble(delta) + " = " + FormatDouble(std::floor(steps)) +
                     " control steps: more than the limit of " + FormatDouble(kMaxClosedLoopSteps) +
                     " (" + of_delta + ")");
  }
}

void ParseSignalCsvTable(const std::string& text_in, const std::string& file, SignalTerm* term) {
  std::string text = text_in;
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);  // a UTF-8 BOM, as in YAML
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  bool header = false;
  auto trim = [](std::string s) {
    const auto b = s.find_first_not_of(" \t\r");
    const auto e = s.find_last_not_of(" \t\r");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  };
  while (std::getline(in, line)) {
    ++lineno;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const std::string at = file + ":" + std::to_string(lineno);
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) fields.push_back(trim(f));
    if (!line.empty() && line.back() == ',') fields.push_back("");
    if (!header) {
      if (fields.size() != 2 || fields[0] != "t" || fields[1] != "value") {
        throw InputError(at + ": expected the header 't,value', got '" + Printable(line) + "'");
      }
      header = true;
      continue;
    }
    if (fields.size() != 2) {
      throw InputError(at + ": expected 2 fields (t,value), got " + std::to_string(fields.size()));
    }
    double v[2];
    for (int i = 0; i < 2; ++i) {
      char* end = nullptr;
      v[i] = std::strtod(fields[i].c_str(), &end);
      if (fields[i].empty() || *end != '\0') {
        throw InputError(at + ": " + (i ? "value" : "t") + " = '" + Printable(fields[i]) +
                         "': not a number");
      }
      if (!std::isfinite(v[i])) {
        throw InputError(at + ": " + (i ? "value" : "t") + " = '" + Printable(fields[i]) +
                         "': not finite");
      }
      // Bounded, so that interpolating between two rows cannot overflow.
      if (std::fabs(v[i]) > kMaxCsvTermMagnitude) {
        throw InputError(at + ": " + (i ? "value" : "t") + " = '" + Printable(fields[i]) +
                         "': exceeds the limit |x| <= " + FormatDouble(kMaxCsvTermMagnitude));
      }
    }
    if (!term->table_t.empty() && !(v[0] > term->table_t.back())) {
      throw InputError(at + ": t = " + FormatDouble(v[0]) + ": times must increase strictly (previous " +
                       FormatDouble(term->table_t.back()) + ")");
    }
    term->table_t.push_back(v[0]);
    term->table_v.push_back(v[1]);
  }
  if (!header) throw InputError(file + ": empty file (expected the header 't,value' and rows)");
  if (term->table_t.empty()) throw InputError(file + ": no data rows after the header");
}

}  // namespace trms

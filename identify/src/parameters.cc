#include "trms/parameters.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "trms/errors.h"
#include "trms/io.h"
#include "trms/model.h"
#include "trms/yaml_util.h"

namespace trms {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

// name, unit, nominal, lower, upper, lower_open, free_by_default, meaning
const std::array<ParameterInfo, kNumParameters> kTable = {{
    {"a1", "kg m^2", 0.0347, 0.0, kInf, true, true, "lumped inertia (pitch)"},
    {"a2", "kg m^2", 0.0013, -kInf, kInf, false, true, "lumped inertia (pitch-yaw coupling, sin)"},
    {"a3", "kg m^2", 2.497e-4, -kInf, kInf, false, true, "lumped inertia (pitch-yaw coupling, cos)"},
    {"a4", "kg m^2", 0.029, 0.0, kInf, true, true, "lumped inertia (yaw, cos^2 part)"},
    {"a5", "kg m^2", 0.0047, 0.0, kInf, true, true, "lumped inertia (yaw, constant part)"},
    {"a6", "kg m^2", 1.24e-5, 0.0, kInf, true, true, "tail rotor inertia"},
    {"a7", "kg m^2", 6.36e-5, 0.0, kInf, true, true, "main rotor inertia"},
    {"b1", "N m", 0.0408, -kInf, kInf, false, true, "lumped gravity moment (cos alpha_v)"},
    {"b2", "N m", 0.2154, 0.0, kInf, true, true, "lumped gravity moment (sin alpha_v)"},
    {"kfv", "N s^2", 1.13e-5, 0.0, kInf, true, true, "main rotor thrust coefficient"},
    {"kfh", "N s^2", 2.23e-6, 0.0, kInf, true, true, "tail rotor thrust coefficient"},
    {"ktv", "N m s^2", 3.646e-7, 0.0, kInf, false, true, "main rotor drag (rotor equation)"},
    {"ktm", "N m s^2", 3.646e-7, 0.0, kInf, false, true, "main rotor drag reaction on yaw"},
    {"kth", "N m s^2", 2.436e-8, 0.0, kInf, false, true, "tail rotor drag (rotor equation)"},
    {"ktt", "N m s^2", 2.436e-8, 0.0, kInf, false, true, "tail rotor drag reaction on pitch"},
    {"Bv", "N m s", 0.6e-2, 0.0, kInf, false, true, "pivot viscous friction, vertical"},
    {"Bh", "N m s", 0.1, 0.0, kInf, false, true, "pivot viscous friction, horizontal"},
    {"Fv", "N m", 0.1e-2, 0.0, kInf, false, true, "pivot Coulomb friction, vertical"},
    {"Fh", "N m", 0.01, 0.0, kInf, false, true, "pivot Coulomb friction, horizontal"},
    {"Bmr", "N m s", 4.5e-5, 0.0, kInf, false, true, "main motor viscous friction"},
    {"Btr", "N m s", 2.3e-5, 0.0, kInf, false, true, "tail motor viscous friction"},
    {"Cc", "N m/rad", 0.016, 0.0, kInf, false, true, "cable spring constant"},
    {"ah0", "rad", -0.4602, -kPi, kPi, false, true, "cable rest yaw angle"},
    {"kg", "s", 0.05, 0.0, kInf, false, true, "gyroscopic coefficient"},
    {"lm", "m", 0.254, 0.0, kInf, true, false, "main part of the beam (measured)"},
    {"lt", "m", 0.282, 0.0, kInf, true, false, "tail part of the beam (measured)"},
    {"H", "m", 0.5, 0.0, kInf, true, false, "pivot height above the base"},
    {"r_mr", "m", 0.155, 0.0, kInf, true, false, "main rotor radius in the ground effect"},
    {"eps_f", "rad/s", 0.01, 0.0, kInf, true, false, "friction smoothing (model setting)"},
    // Structural (docs/model.md "Actuator", "Asymmetric propellers"): only in
    // the models whose ModelStructure uses them.
    {"kum", "N m/V", 0.015, 0.0, kInf, true, true, "main motor torque per volt (input: voltage)"},
    {"kut", "N m/V", 0.004, 0.0, kInf, true, true, "tail motor torque per volt (input: voltage)"},
    {"kfv_neg", "N s^2", 1.13e-5, 0.0, kInf, true, true, "main rotor thrust coefficient, omega_m < 0"},
    {"kfh_neg", "N s^2", 2.23e-6, 0.0, kInf, true, true, "tail rotor thrust coefficient, omega_t < 0"},
    {"ktv_neg", "N m s^2", 3.646e-7, 0.0, kInf, false, true, "main rotor drag (rotor eq.), omega_m < 0"},
    {"ktm_neg", "N m s^2", 3.646e-7, 0.0, kInf, false, true, "main rotor drag reaction on yaw, omega_m < 0"},
    {"kth_neg", "N m s^2", 2.436e-8, 0.0, kInf, false, true, "tail rotor drag (rotor eq.), omega_t < 0"},
    {"ktt_neg", "N m s^2", 2.436e-8, 0.0, kInf, false, true, "tail rotor drag reaction on pitch, omega_t < 0"},
}};

std::string DomainText(const ParameterInfo& info) {
  std::ostringstream ss;
  if (info.lower == -kInf && info.upper == kInf) return "any finite value";
  if (info.upper == kInf) {
    ss << "must be " << (info.lower_open ? "> " : ">= ") << FormatDouble(info.lower);
  } else {
    ss << "must be in [" << FormatDouble(info.lower) << ", " << FormatDouble(info.upper) << "]";
  }
  return ss.str();
}

bool InDomain(const ParameterInfo& info, double v) {
  if (!std::isfinite(v)) return false;
  if (info.lower_open ? !(v > info.lower) : !(v >= info.lower)) return false;
  return v <= info.upper;
}
}  // namespace

const std::array<ParameterInfo, kNumParameters>& ParameterTable() { return kTable; }

const char* InputKindName(InputKind k) { return k == InputKind::kVoltage ? "voltage" : "torque"; }

bool IsTorqueScale(int index) {
  if (index >= kKum) return true;  // kum, kut and the negative-speed coefficients
  return index <= kBtr || index == kCc;
}

int PositivePartner(int negative_index) {
  static constexpr int kPartner[kNumNegative] = {kKfv, kKfh, kKtv, kKtm, kKth, kKtt};
  return kPartner[negative_index - kKfvNeg];
}

int ParameterIndexOf(const std::string& name) {
  for (int i = 0; i < kNumParameters; ++i) {
    if (name == kTable[i].name) return i;
  }
  return -1;
}

Parameters NominalParameters() {
  Parameters p;
  for (int i = 0; i < kNumParameters; ++i) p[i] = kTable[i].nominal;
  return p;
}

std::vector<std::string> ValidateParameters(const Parameters& p) {
  std::vector<std::string> problems;
  for (int i = 0; i < kNumParameters; ++i) {
    if (!p.structure.IsActive(i)) continue;  // not part of this model
    if (!InDomain(kTable[i], p[i])) {
      problems.push_back(std::string(kTable[i].name) + " = " + FormatDouble(p[i]) + ": " +
                         DomainText(kTable[i]));
    }
  }
  if (!problems.empty()) return problems;
  // Ground effect: H + lm sin(alpha_v) > r_mr / 4 for every pitch in [-pi/2, pi/2].
  if (!(4.0 * (p.H - p.lm) > p.r_mr)) {
    problems.push_back("H = " + FormatDouble(p.H) + ", lm = " + FormatDouble(p.lm) +
                       ", r_mr = " + FormatDouble(p.r_mr) +
                       ": the ground-effect term needs 4 (H - lm) > r_mr");
  }
  // M(alpha_v) SPD over the pitch range [-pi/2, pi/2], checked on a fine grid
  // with the model's own MassMatrix.
  for (int k = 0; k <= 180; ++k) {
    const double av = -kPi / 2 + kPi * k / 180.0;
    const Eigen::LLT<Eigen::Matrix4d> llt(MassMatrix(av, p));
    if (llt.info() != Eigen::Success) {
      std::ostringstream ss;
      ss << "a1..a7: the mass matrix M is not positive definite at alpha_v = " << av
         << " rad (it needs a1 > a6 and (a1 - a6)(a5 + (a4 - a7) cos^2) > (a2 sin - a3 cos)^2)";
      problems.push_back(ss.str());
      break;
    }
  }
  return problems;
}

Parameters LoadParameters(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  if (!root.IsMap()) {
    throw InputError(path + ": expected a map of parameter names to numbers");
  }
  Parameters p = NominalParameters();
  // `input` first: it decides which keys the file must and may have.
  bool input_seen = false;
  for (const auto& kv : root) {
    if (!kv.first.IsScalar() || kv.first.Scalar() != "input") continue;
    if (input_seen) throw InputError(YamlWhere(path, kv.first) + ": duplicate key 'input'");
    input_seen = true;
    const std::string v = kv.second.IsScalar() ? kv.second.Scalar() : std::string();
    if (v == "voltage") {
      p.structure.input = InputKind::kVoltage;
    } else if (v != "torque") {
      throw InputError(YamlWhere(path, kv.second) + ": input = '" +
                       (kv.second.IsScalar() ? Printable(v) : std::string("(not a scalar)")) +
                       "': expected torque (inputs tau_m, tau_t [N m]) or voltage (inputs u_m, "
                       "u_t [V], with the actuator gains kum, kut)");
    }
  }
  const bool voltage = p.structure.input == InputKind::kVoltage;
  std::set<int> seen;
  for (const auto& kv : root) {
    if (!kv.first.IsScalar()) throw InputError(YamlWhere(path, kv.first) + ": a key must be a name");
    const std::string key = kv.first.Scalar();
    if (key == "input") continue;
    const int idx = ParameterIndexOf(key);
    if (idx < 0) {
      std::string known = "input";
      for (const auto& info : kTable) known += std::string(", ") + info.name;
      throw InputError(YamlWhere(path, kv.first) + ": unknown key '" + key +
                       "' (known keys: " + known + ")");
    }
    if (seen.count(idx)) throw InputError(YamlWhere(path, kv.first) + ": duplicate key '" + key + "'");
    if ((idx == kKum || idx == kKut) && !voltage) {
      throw InputError(YamlWhere(path, kv.first) + ": " + key +
                       " is the actuator gain of a voltage-input model [N m/V], but this file is "
                       "`input: torque` (the default); add `input: voltage` or remove " + key);
    }
    seen.insert(idx);
    const double v = YamlNumber(path, kv.second, key);
    if (!InDomain(kTable[idx], v)) {
      throw InputError(YamlWhere(path, kv.second) + ": " + key + " = " + FormatDouble(v) + ": " +
                       DomainText(kTable[idx]) + " [" + kTable[idx].unit + "]");
    }
    p[idx] = v;
    if (idx >= kKfvNeg) p.structure.negative[static_cast<size_t>(idx - kKfvNeg)] = true;
  }
  std::string missing;
  for (int i = 0; i < kNumParameters; ++i) {
    if (p.structure.IsActive(i) && !seen.count(i)) {
      missing += std::string(missing.empty() ? "" : ", ") + kTable[i].name;
    }
  }
  if (!missing.empty()) {
    throw InputError(path + ": missing keys: " + missing +
                     (voltage && (!seen.count(kKum) || !seen.count(kKut))
                          ? " (`input: voltage` needs the actuator gains kum, kut [N m/V])"
                          : ""));
  }
  const auto problems = ValidateParameters(p);
  if (!problems.empty()) throw InputError(path + ": " + problems.front());
  return p;
}

void CheckSameInput(const Parameters& model, const std::string& model_source,
                    const Parameters& plant, const std::string& plant_source) {
  if (model.structure.input == plant.structure.input) return;
  const std::string m = InputKindName(model.structure.input);
  const std::string q = InputKindName(plant.structure.input);
  throw InputError(plant_source + ": a " + q + "-input plant (`input: " + q + "`), but " +
                   model_source + " is a " + m + "-input model (`input: " + m +
                   "`): the controller's inputs would be read in the wrong unit; give both the "
                   "same `input`");
}

void SaveParameters(const std::string& path, const Parameters& p,
                    const std::vector<std::string>& header) {
  std::ostringstream out;
  for (const auto& line : header) out << "# " << line << "\n";
  out << "# TRMS parameters (keys and units of docs/model.md).\n";
  if (p.structure.input == InputKind::kVoltage) {
    out << "input: voltage          # inputs u_m, u_t [V]; torques kum u_m, kut u_t\n";
  }
  for (int i = 0; i < kNumParameters; ++i) {
    if (!p.structure.IsActive(i)) continue;
    std::string key = std::string(kTable[i].name) + ":";
    key.resize(std::max<size_t>(7, key.size() + 1), ' ');
    std::string value = FormatDouble(p[i]);
    value.resize(24, ' ');
    out << key << value << "# [" << kTable[i].unit << "] " << kTable[i].meaning << "\n";
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace trms

// The TRMS parameter set: every constant of docs/model.md's table, with
// its unit and valid domain, as one named struct usable with double and
// ceres::Jet scalars.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace trms {

// Index of each parameter; the order is the order of the parameter file and of
// every parameter vector in the toolkit (identification, covariance, reports).
enum ParameterIndex : int {
  kA1, kA2, kA3, kA4, kA5, kA6, kA7,
  kB1, kB2,
  kKfv, kKfh, kKtv, kKtm, kKth, kKtt,
  kBv, kBh, kFv, kFh, kBmr, kBtr,
  kCc, kAh0, kKg,
  kLm, kLt, kH, kRmr, kEpsF,
  // Structural parameters: present only in the models that use them
  // (ModelStructure::IsActive), absent from torque-input, symmetric files.
  kKum, kKut,                                   // actuator gains (input: voltage)
  kKfvNeg, kKfhNeg, kKtvNeg, kKtmNeg, kKthNeg, kKttNeg,  // negative-speed branch
  kNumParameters
};

// The first structural parameter; every index below it is in every model.
constexpr int kFirstStructural = kKum;
// The negative-speed coefficients, in the order of their positive partners
// kfv, kfh, ktv, ktm, kth, ktt.
constexpr int kNumNegative = 6;

// What the model's input u is (docs/model.md "Actuator").
enum class InputKind {
  kTorque,   // u = (tau_m, tau_t) [N m], the motor torques (the default)
  kVoltage,  // u = (u_m, u_t) [V]; the torques are kum u_m, kut u_t
};
const char* InputKindName(InputKind k);  // "torque", "voltage"

// The optional structure of a parameter set: its input kind and which
// propeller coefficients have a separate negative-speed branch
// (docs/model.md "Asymmetric propellers"). The default is Table I's model:
// torque input, symmetric propellers.
struct ModelStructure {
  InputKind input = InputKind::kTorque;
  std::array<bool, kNumNegative> negative{};  // indexed by parameter - kKfvNeg

  // Whether parameter `index` enters this model (and its files and reports).
  bool IsActive(int index) const {
    if (index < kFirstStructural) return true;
    if (index == kKum || index == kKut) return input == InputKind::kVoltage;
    return negative[static_cast<size_t>(index - kKfvNeg)];
  }
  bool Asymmetric() const {
    for (bool b : negative) {
      if (b) return true;
    }
    return false;
  }
  bool operator==(const ModelStructure& o) const { return input == o.input && negative == o.negative; }
  bool operator!=(const ModelStructure& o) const { return !(*this == o); }
};

// The torque scale of a voltage-input model (docs/model.md "Actuator"):
// whether parameter `index` is a torque-scale constant, i.e. one that scales
// with every other one under p -> lambda p without changing the motion
// (M qddot = I - N is homogeneous in them when no input is a torque):
// a1..a7, b1, b2, the thrust and drag coefficients, the frictions, Cc, kum,
// kut. Fixing one of them at a known value sets the scale.
bool IsTorqueScale(int index);

// The positive partner of a negative-speed coefficient (kKfvNeg -> kKfv, ...).
int PositivePartner(int negative_index);

// Static description of one parameter (docs/model.md's table).
struct ParameterInfo {
  const char* name;         // key in the parameter file
  const char* unit;         // SI unit
  double nominal;           // Table I / docs/model.md value
  double lower;             // valid domain [lower, upper] (or open, see below)
  double upper;
  bool lower_open;          // true: value must be > lower (strict)
  bool free_by_default;     // free in `trms identify` unless --fix
  const char* meaning;
};

// The table, indexed by ParameterIndex.
const std::array<ParameterInfo, kNumParameters>& ParameterTable();

// Index of a parameter by name, or -1.
int ParameterIndexOf(const std::string& name);

// The parameter set, templated on the scalar so the one model can be evaluated
// with double (simulation) and ceres::Jet (linearisation, fit).
// Units: see ParameterTable(); comments give docs/model.md's meaning.
template <typename T>
struct ParameterSet {
  T a1, a2, a3, a4, a5, a6, a7;  // lumped inertias [kg m^2]
  T b1, b2;                      // lumped gravity moments [N m]
  T kfv, kfh;                    // main / tail thrust coefficients [N s^2]
  T ktv, ktm;                    // main rotor drag (rotor eq.) / reaction on yaw [N m s^2]
  T kth, ktt;                    // tail rotor drag (rotor eq.) / reaction on pitch [N m s^2]
  T Bv, Bh;                      // pivot viscous friction [N m s]
  T Fv, Fh;                      // pivot Coulomb friction [N m]
  T Bmr, Btr;                    // motor viscous friction [N m s]
  T Cc;                          // cable spring constant [N m/rad]
  T ah0;                         // cable rest yaw angle [rad]
  T kg;                          // gyroscopic coefficient [s]
  T lm, lt;                      // beam lengths [m]
  T H;                           // pivot height [m]
  T r_mr;                        // main rotor radius in the ground effect [m]
  T eps_f;                       // friction smoothing [rad/s]
  T kum, kut;                    // actuator gains, main / tail [N m/V] (input: voltage)
  T kfv_neg, kfh_neg;            // thrust coefficients for omega < 0 [N s^2]
  T ktv_neg, ktm_neg;            // main rotor drag for omega_m < 0 [N m s^2]
  T kth_neg, ktt_neg;            // tail rotor drag for omega_t < 0 [N m s^2]
  // Which of the structural members above are in use (not a parameter).
  ModelStructure structure;

  using Member = T ParameterSet::*;
  static const std::array<Member, kNumParameters>& Members() {
    static const std::array<Member, kNumParameters> m = {
        &ParameterSet::a1,  &ParameterSet::a2,  &ParameterSet::a3,  &ParameterSet::a4,
        &ParameterSet::a5,  &ParameterSet::a6,  &ParameterSet::a7,  &ParameterSet::b1,
        &ParameterSet::b2,  &ParameterSet::kfv, &ParameterSet::kfh, &ParameterSet::ktv,
        &ParameterSet::ktm, &ParameterSet::kth, &ParameterSet::ktt, &ParameterSet::Bv,
        &ParameterSet::Bh,  &ParameterSet::Fv,  &ParameterSet::Fh,  &ParameterSet::Bmr,
        &ParameterSet::Btr, &ParameterSet::Cc,  &ParameterSet::ah0, &ParameterSet::kg,
        &ParameterSet::lm,  &ParameterSet::lt,  &ParameterSet::H,   &ParameterSet::r_mr,
        &ParameterSet::eps_f, &ParameterSet::kum,     &ParameterSet::kut,
        &ParameterSet::kfv_neg, &ParameterSet::kfh_neg, &ParameterSet::ktv_neg,
        &ParameterSet::ktm_neg, &ParameterSet::kth_neg, &ParameterSet::ktt_neg};
    return m;
  }
  T& operator[](int i) { return this->*Members()[static_cast<size_t>(i)]; }
  const T& operator[](int i) const { return this->*Members()[static_cast<size_t>(i)]; }

  // Element-wise conversion, e.g. ParameterSet<double> -> ParameterSet<Jet>.
  template <typename U>
  ParameterSet<U> Cast() const {
    ParameterSet<U> out;
    for (int i = 0; i < kNumParameters; ++i) out[i] = U((*this)[i]);
    out.structure = structure;
    return out;
  }
};

using Parameters = ParameterSet<double>;

// docs/model.md's values (Table I with the fixes), torque input and
// symmetric propellers; the structural parameters hold their nominal values
// (unused until `structure` activates them).
Parameters NominalParameters();

// Checks every active value against its domain and the cross-parameter conditions
// (ground-effect denominator positive and M SPD over the pitch range
// [-pi/2, pi/2]). Returns an empty list when valid, else one message per
// problem ("a1 = -1: must be > 0").
std::vector<std::string> ValidateParameters(const Parameters& p);

// Parameter files (YAML, flat map key: value; see data/params/table1.yaml).
// Optional keys: `input: torque|voltage` (default torque; voltage requires kum
// and kut, torque rejects them) and the negative-speed coefficients kfv_neg
// ... ktt_neg, each of which, when present, gives its coefficient a separate
// branch for a negative rotor speed. Rejects unknown keys, missing keys (all
// listed), non-numeric or non-finite values and values outside the domain,
// naming the file, key and value. Throws trms::InputError.
Parameters LoadParameters(const std::string& path);

// Throws InputError when `plant` does not take the same input as `model`
// (the controller designed on a voltage model outputs volts: its plant must
// read volts), naming both sources.
void CheckSameInput(const Parameters& model, const std::string& model_source,
                    const Parameters& plant, const std::string& plant_source);

// Writes a parameter file with the same schema (unit comments included; the
// `input` key and the structural parameters only where p.structure uses
// them), atomically. `header` lines are written as comments at the top.
void SaveParameters(const std::string& path, const Parameters& p,
                    const std::vector<std::string>& header = {});

}  // namespace trms

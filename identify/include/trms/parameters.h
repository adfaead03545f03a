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
  kNumParameters
};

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
        &ParameterSet::eps_f};
    return m;
  }
  T& operator[](int i) { return this->*Members()[static_cast<size_t>(i)]; }
  const T& operator[](int i) const { return this->*Members()[static_cast<size_t>(i)]; }

  // Element-wise conversion, e.g. ParameterSet<double> -> ParameterSet<Jet>.
  template <typename U>
  ParameterSet<U> Cast() const {
    ParameterSet<U> out;
    for (int i = 0; i < kNumParameters; ++i) out[i] = U((*this)[i]);
    return out;
  }
};

using Parameters = ParameterSet<double>;

// docs/model.md's values (Table I with the fixes).
Parameters NominalParameters();

// Checks every value against its domain and the cross-parameter conditions
// (ground-effect denominator positive and M SPD over the pitch range
// [-pi/2, pi/2]). Returns an empty list when valid, else one message per
// problem ("a1 = -1: must be > 0").
std::vector<std::string> ValidateParameters(const Parameters& p);

// Parameter files (YAML, flat map key: value; see data/params/table1.yaml).
// Rejects unknown keys, missing keys (all listed), non-numeric or non-finite
// values and values outside the domain, naming the file, key and value.
// Throws trms::InputError.
Parameters LoadParameters(const std::string& path);

// Writes a parameter file with the same schema (unit comments included),
// atomically. `header` lines are written as comments at the top.
void SaveParameters(const std::string& path, const Parameters& p,
                    const std::vector<std::string>& header = {});

}  // namespace trms

// The TRMS dynamics of docs/model.md, written once.
//
//   M(q) (ddalpha_v, ddalpha_h, domega_m, domega_t)^T = I(x, u, d) - N(q, qdot)
//   xdot = (dalpha_v, dalpha_h, ddalpha_v, ddalpha_h, domega_m, domega_t)
//
// TrmsModel is a templated functor: the simulator evaluates it with double,
// the linearisation (controller, CVODE Jacobian) and the Ceres residuals with
// ceres::Jet. There is no second, hand-derived copy of the equations or of
// their derivatives anywhere in trms.
#pragma once

#include <array>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Cholesky>

#include "trms/parameters.h"

namespace trms {

constexpr int kNx = 6;  // state size
constexpr int kNu = 2;  // inputs
constexpr int kNd = 2;  // disturbances
constexpr int kNy = 2;  // outputs

// State components (also the log's column order after t and the inputs).
enum StateIndex : int { kAlphaV = 0, kAlphaH, kDAlphaV, kDAlphaH, kOmegaM, kOmegaT };
// Input components: the motor torques (tau_m, tau_t) of a torque-input model,
// the motor voltages (u_m, u_t) of a voltage-input one (InputKind).
enum InputIndex : int { kTauM = 0, kTauT };

using StateVector = Eigen::Matrix<double, kNx, 1>;
using InputVector = Eigen::Matrix<double, kNu, 1>;
using DisturbanceVector = Eigen::Matrix<double, kNd, 1>;
using OutputVector = Eigen::Matrix<double, kNy, 1>;
using StateMatrix = Eigen::Matrix<double, kNx, kNx>;
using InputMatrix = Eigen::Matrix<double, kNx, kNu>;

// Names used in logs, reports and traces.
const char* StateName(int i);  // alpha_v, alpha_h, dalpha_v, dalpha_h, omega_m, omega_t
const char* StateUnit(int i);  // rad, rad, rad/s, rad/s, rad/s, rad/s
const char* InputName(int i);  // tau_m, tau_t (the torque-input names)
const char* InputName(InputKind kind, int i);  // tau_m, tau_t or u_m, u_t
const char* InputUnit(InputKind kind);  // "N m" or "V"
const char* DisturbanceName(int i);  // d_v, d_h

// The mass matrix M(q) of docs/model.md (it depends on the pitch only):
//   | a1    i12    0      a6 |   i12 = a2 sin(alpha_v) - a3 cos(alpha_v)
//   | i12   i22    a7 c   0  |   i22 = a5 + a4 cos^2(alpha_v)
//   | 0     a7 c   a7     0  |
//   | a6    0      0      a6 |
template <typename T>
Eigen::Matrix<T, 4, 4> MassMatrixSinCos(const T& s, const T& c, const ParameterSet<T>& p) {
  const T i12 = p.a2 * s - p.a3 * c;
  const T i22 = p.a5 + p.a4 * c * c;
  Eigen::Matrix<T, 4, 4> M;
  M << p.a1, i12, T(0), p.a6,
       i12, i22, p.a7 * c, T(0),
       T(0), p.a7 * c, p.a7, T(0),
       p.a6, T(0), T(0), p.a6;
  return M;
}
template <typename T>
Eigen::Matrix<T, 4, 4> MassMatrix(const T& alpha_v, const ParameterSet<T>& p) {
  using std::cos;
  using std::sin;
  return MassMatrixSinCos(T(sin(alpha_v)), T(cos(alpha_v)), p);
}

// Solves M a = b for the mass matrix above (MassMatrixSinCos's pattern:
// M(0,2) = M(1,3) = M(2,3) = 0, M(0,3) = M(3,3) = a6), by its structure:
// rows 2 and 3 give a_2 = (b_2 - a7 c a_1) / a7 and a_3 = (b_3 - a6 a_0) / a6,
// and (a_0, a_1) solve the 2x2 Schur complement of diag(a6, a7),
//   S = | a1 - a6   i12         |   S (a_0, a_1) = (b_0 - b_3, b_1 - c b_2).
//       | i12       i22 - a7 c^2 |
// M is positive definite exactly when a6, a7 > 0 and S is, so the check is
// the Cholesky test's. Three divisions and no square root instead of a
// general 4x4 Cholesky: it was a fifth of the plant's time in the closed
// loop (BM_ClosedLoopFig4LqrHover). Returns false when M is not positive
// definite (a pivot that is not > 0, NaN included).
template <typename T>
bool SolveMassMatrix(const Eigen::Matrix<T, 4, 4>& M, const Eigen::Matrix<T, 4, 1>& b,
                     Eigen::Matrix<T, 4, 1>* a) {
  const T& a6 = M(3, 3);
  const T& a7 = M(2, 2);
  if (!(a6 > T(0)) || !(a7 > T(0))) return false;
  const T g3 = M(0, 3) / a6;  // 1
  const T g2 = M(1, 2) / a7;  // c
  const T s00 = M(0, 0) - g3 * M(0, 3);
  const T s01 = M(0, 1);
  const T s11 = M(1, 1) - g2 * M(1, 2);
  const T det = s00 * s11 - s01 * s01;
  if (!(s00 > T(0)) || !(det > T(0))) return false;
  const T r0 = b(0) - g3 * b(3);
  const T r1 = b(1) - g2 * b(2);
  const T a0 = (s11 * r0 - s01 * r1) / det;
  const T a1 = (s00 * r1 - s01 * r0) / det;
  (*a)(0) = a0;
  (*a)(1) = a1;
  (*a)(2) = (b(2) - M(1, 2) * a1) / a7;
  (*a)(3) = (b(3) - M(0, 3) * a0) / a6;
  return true;
}

struct TrmsModel {
  // x: state (6) [rad, rad/s], u: inputs (2): the motor torques [N m], or the
  // motor voltages [V] of a voltage-input model (torque = kum u_m, kut u_t);
  // d: disturbance torques on pitch and yaw (2) [N m]; writes xdot (6).
  // Returns false when the state is outside the model's domain (M not positive
  // definite, ground-effect denominator not positive) or a value is not finite.
  // With p.structure's defaults (torque input, symmetric propellers) this is
  // Table I's model exactly: the structural parameters are not read.
  template <typename T>
  bool operator()(const T* x, const T* u, const T* d, const ParameterSet<T>& p, T* xdot) const {
    Eigen::Matrix<T, 4, 4> M;
    Eigen::Matrix<T, 4, 1> rhs;
    T ratio2;
    Sides(x, u, d, p, &M, &rhs, &ratio2);

    // M is SPD over the valid domain: solved by its structure, never inverted.
    Eigen::Matrix<T, 4, 1> acc;
    if (!SolveMassMatrix(M, rhs, &acc)) return false;

    xdot[0] = x[kDAlphaV];
    xdot[1] = x[kDAlphaH];
    xdot[2] = acc(0);
    xdot[3] = acc(1);
    xdot[4] = acc(2);
    xdot[5] = acc(3);
    for (int i = 0; i < kNx; ++i) {
      if (!IsFiniteScalar(xdot[i])) return false;
    }
    return ratio2 < T(1);
  }

  // The two sides of the model's equation M(q) a = I(x, u, d) - N(q, qdot):
  // M, rhs = I - N, and the ground effect's (r_mr / (4 (H + lm sin alpha_v)))^2
  // (the model's domain: < 1). operator() solves it for a; --init auto
  // (initial_estimate) differentiates the equation error M a - rhs, which is
  // linear in most constants, without the solve.
  template <typename T>
  void Sides(const T* x, const T* u, const T* d, const ParameterSet<T>& p, Eigen::Matrix<T, 4, 4>* M,
             Eigen::Matrix<T, 4, 1>* rhs_out, T* ratio2) const {
    using std::abs;
    using std::cos;
    using std::sin;
    using std::tanh;
    const T s = sin(x[kAlphaV]);
    const T c = cos(x[kAlphaV]);
    const T dv = x[kDAlphaV];
    const T dh = x[kDAlphaH];
    const T wm = x[kOmegaM];
    const T wt = x[kOmegaT];

    *M = MassMatrixSinCos(s, c, p);

    // Coriolis/centrifugal and gravity terms N(q, qdot). c31 uses dalpha_h
    // (docs/model.md [fix]).
    const T c12 = s * (p.a4 * dh * c + p.a7 * wm);
    const T c21 = T(-2) * p.a4 * s * c * dh - p.a7 * wm * s + (p.a2 * c + p.a3 * s) * dv;
    const T c31 = -p.a7 * dh * s;

    // Thrust and drag: k w|w| is C1, kept exact. sgn(v) -> tanh(v / eps_f).
    // Asymmetric propellers: a coefficient with a negative-speed branch takes
    // it where its rotor turns backwards (k w|w| stays C1: 0 with slope 0 at 0).
    const std::array<bool, kNumNegative>& neg = p.structure.negative;
    const bool wm_back = wm < T(0);
    const bool wt_back = wt < T(0);
    const T& kfv = neg[0] && wm_back ? p.kfv_neg : p.kfv;
    const T& kfh = neg[1] && wt_back ? p.kfh_neg : p.kfh;
    const T& ktv = neg[2] && wm_back ? p.ktv_neg : p.ktv;
    const T& ktm = neg[3] && wm_back ? p.ktm_neg : p.ktm;
    const T& kth = neg[4] && wt_back ? p.kth_neg : p.kth;
    const T& ktt = neg[5] && wt_back ? p.ktt_neg : p.ktt;
    const T wm2 = wm * abs(wm);
    const T wt2 = wt * abs(wt);
    const T ratio = p.r_mr / (T(4) * (p.H + p.lm * s));
    const T ground = T(1) / (T(1) - ratio * ratio);
    const T Tm = p.lm * kfv * wm2 * ground;
    // The actuator: the motor torques from the input.
    const bool volts = p.structure.input == InputKind::kVoltage;
    const T tau_m = volts ? T(p.kum * u[0]) : u[0];
    const T tau_t = volts ? T(p.kut * u[1]) : u[1];

    Eigen::Matrix<T, 4, 1>& rhs = *rhs_out;
    rhs(0) = Tm - ktt * wt2 - p.Bv * dv - p.Fv * tanh(dv / p.eps_f) - p.kg * Tm * dh * c +
             d[0] - (c12 * dh + p.b2 * s + p.b1 * c);
    rhs(1) = p.lt * kfh * wt2 * c - ktm * wm2 * c - p.Bh * dh - p.Fh * tanh(dh / p.eps_f) -
             p.Cc * (x[kAlphaH] - p.ah0) + d[1] - c21 * dv;
    rhs(2) = tau_m - ktv * wm2 - p.Bmr * wm - c31 * dv;
    rhs(3) = tau_t - kth * wt2 - p.Btr * wt;
    *ratio2 = ratio * ratio;
  }

 private:
  template <typename T>
  static bool IsFiniteScalar(const T& v) {
    using std::isfinite;
    return isfinite(v);
  }
};

// f(x, u, d) with double; returns false outside the model's domain.
bool EvaluateModel(const Parameters& p, const StateVector& x, const InputVector& u,
                   const DisturbanceVector& d, StateVector* xdot);

// The model linearised at (x, u, d) by forward-mode autodiff (ceres::Jet) of
// TrmsModel: f, A = df/dx, B = df/du. docs/model.md step 2.
struct Linearization {
  StateVector f;
  StateMatrix A;
  InputMatrix B;
  bool ok = false;  // false when the model is not defined at (x, u, d)
};
Linearization Linearize(const Parameters& p, const StateVector& x, const InputVector& u,
                        const DisturbanceVector& d = DisturbanceVector::Zero());

// An equilibrium at fixed angles: x = (alpha_v, alpha_h, 0, 0, omega_m,
// omega_t), u = (tau_m, tau_t) (u_m, u_t in V for a voltage-input model) with
// f(x, u, 0) = 0, found by Newton's method on the autodiff Jacobian of the
// model. The hover of docs/model.md is
// ComputeEquilibrium(p, 0, 0).
struct Equilibrium {
  StateVector x = StateVector::Zero();
  InputVector u = InputVector::Zero();
  bool converged = false;
  int iterations = 0;
  double residual = 0;  // ||f(x, u, 0)||_inf at the returned point
};
Equilibrium ComputeEquilibrium(const Parameters& p, double alpha_v, double alpha_h);

// The rest state with the rotors off: the pitch where gravity balances
// (atan2(-b1, b2)) and the cable's rest yaw ah0.
StateVector RestState(const Parameters& p);

// The output y = C x, C = [I_2 0_{2x4}].
inline OutputVector Output(const StateVector& x) { return x.head<kNy>(); }

}  // namespace trms

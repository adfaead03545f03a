#include "trms/model.h"

#include <cmath>

#include <ceres/jet.h>
#include <Eigen/LU>

namespace trms {

namespace {
constexpr const char* kStateNames[kNx] = {"alpha_v", "alpha_h", "dalpha_v",
                                          "dalpha_h", "omega_m", "omega_t"};
constexpr const char* kStateUnits[kNx] = {"rad", "rad", "rad/s", "rad/s", "rad/s", "rad/s"};
constexpr const char* kInputNames[kNu] = {"tau_m", "tau_t"};
constexpr const char* kDisturbanceNames[kNd] = {"d_v", "d_h"};
}  // namespace

const char* StateName(int i) { return kStateNames[i]; }
const char* StateUnit(int i) { return kStateUnits[i]; }
const char* InputName(int i) { return kInputNames[i]; }
const char* InputName(InputKind kind, int i) {
  static constexpr const char* kVoltageNames[kNu] = {"u_m", "u_t"};
  return kind == InputKind::kVoltage ? kVoltageNames[i] : kInputNames[i];
}
const char* InputUnit(InputKind kind) { return kind == InputKind::kVoltage ? "V" : "N m"; }
const char* DisturbanceName(int i) { return kDisturbanceNames[i]; }

bool EvaluateModel(const Parameters& p, const StateVector& x, const InputVector& u,
                   const DisturbanceVector& d, StateVector* xdot) {
  return TrmsModel()(x.data(), u.data(), d.data(), p, xdot->data());
}

Linearization Linearize(const Parameters& p, const StateVector& x, const InputVector& u,
                        const DisturbanceVector& d) {
  // One forward-mode pass with 8 dual directions: 6 states + 2 inputs.
  using Jet = ceres::Jet<double, kNx + kNu>;
  Jet xj[kNx], uj[kNu], dj[kNd], fj[kNx];
  for (int i = 0; i < kNx; ++i) xj[i] = Jet(x(i), i);
  for (int i = 0; i < kNu; ++i) uj[i] = Jet(u(i), kNx + i);
  for (int i = 0; i < kNd; ++i) dj[i] = Jet(d(i));
  const ParameterSet<Jet> pj = p.Cast<Jet>();
  Linearization lin;
  lin.ok = TrmsModel()(xj, uj, dj, pj, fj);
  for (int r = 0; r < kNx; ++r) {
    lin.f(r) = fj[r].a;
    lin.A.row(r) = fj[r].v.template head<kNx>().transpose();
    lin.B.row(r) = fj[r].v.template tail<kNu>().transpose();
  }
  return lin;
}

Equilibrium ComputeEquilibrium(const Parameters& p, double alpha_v, double alpha_h) {
  // Unknowns z = (omega_m, omega_t, tau_m, tau_t); residual f_3..f_6 = 0 with
  // the pivot at rest. The starting guess is the Table I hover; Newton steps
  // are damped by halving until the residual decreases.
  Equilibrium eq;
  StateVector x;
  x << alpha_v, alpha_h, 0, 0, 120.0, 140.0;
  InputVector u(0.0106, 0.0037);  // [N m]
  if (p.structure.input == InputKind::kVoltage) u = InputVector(0.0106 / p.kum, 0.0037 / p.kut);
  const DisturbanceVector d = DisturbanceVector::Zero();
  auto residual_of = [&](const Linearization& lin) {
    return lin.f.tail<4>().cwiseAbs().maxCoeff();
  };
  Linearization lin = Linearize(p, x, u, d);
  if (!lin.ok) return eq;
  double res = residual_of(lin);
  for (eq.iterations = 0; eq.iterations < 50 && res > 1e-13; ++eq.iterations) {
    Eigen::Matrix4d J;
    J.leftCols<2>() = lin.A.block<4, 2>(2, kOmegaM);
    J.rightCols<2>() = lin.B.bottomRows<4>();
    const Eigen::FullPivLU<Eigen::Matrix4d> lu(J);
    if (!lu.isInvertible()) break;
    const Eigen::Vector4d step = lu.solve(-lin.f.tail<4>());
    double lambda = 1.0;
    bool improved = false;
    for (int k = 0; k < 30; ++k, lambda *= 0.5) {
      StateVector xn = x;
      InputVector un = u;
      xn.tail<2>() += lambda * step.head<2>();
      un += lambda * step.tail<2>();
      const Linearization ln = Linearize(p, xn, un, d);
      if (ln.ok && residual_of(ln) < res) {
        x = xn;
        u = un;
        lin = ln;
        res = residual_of(ln);
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  eq.x = x;
  eq.u = u;
  eq.residual = res;
  // Relative to the size of the terms that balance (gravity ~ b1 / a1).
  eq.converged = res <= 1e-10;
  return eq;
}

StateVector RestState(const Parameters& p) {
  StateVector x = StateVector::Zero();
  x(kAlphaV) = std::atan2(-p.b1, p.b2);
  x(kAlphaH) = p.ah0;
  return x;
}

}  // namespace trms

// The steady-state matrix of docs/model.md step 3 (paper eq. (6)-(7)),
//
//   F = [A B; C 0]  (8x8),   (x_s, u_s) = F^-1 (rhs_x; rhs_y),
//
// factorised once per sample after equilibration: F_s = D_r F D_c with D_r
// scaling every row and then D_c every column of D_r F to a largest entry in
// [1, 2) (powers of two, so exact). F mixes units (B's entries are ~1/a7 ~ 1e4,
// C's are 1), so the reciprocal condition number of the raw F depends on the
// units; that of F_s is the structural measure step 3 needs ("F singular").
// Fixed size, allocation-free.
//
// Two paths, the same F_s:
// - the TRMS's (structured): A's first rows are e_2', e_3' (the angles'
//   derivatives are the rates) and B has no input there, as at every
//   linearisation of the model. Then F's rows 0, 1, 6, 7 give x_2, x_3, x_0,
//   x_1 directly and the rest is the 4x4 system M = [A(2:5, 4:5) B(2:5, :)]
//   in (omega_m, omega_t, u): M_s = its block of F_s is factorised
//   (PartialPivLU), and F_s^-1 follows from M_s^-1 in closed form, so rcond
//   is the exact 1-norm reciprocal condition number 1 / (|F_s|_1 |F_s^-1|_1);
// - any other A, B (general): an 8x8 PartialPivLU of F_s, rcond its 1-norm
//   estimate (PartialPivLU::rcond, an upper bound of the exact value within
//   a small factor).
// The structured path costs a third of the general one (BM_SteadyState*),
// and the controller factorises F at every sample.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>

#include "trms/model.h"

namespace trms {

class SteadyStateMatrix {
 public:
  using Matrix8 = Eigen::Matrix<double, kNx + kNu, kNx + kNu>;
  using Vector8 = Eigen::Matrix<double, kNx + kNu, 1>;
  enum class Path { kAuto, kGeneral };  // kGeneral: the 8x8 LU whatever A, B

  explicit SteadyStateMatrix(Path path = Path::kAuto) : path_(path) {}

  // Builds F from A, B (C = [I_2 0]) and factorises it; returns rcond (0 when
  // F has a zero row or column or a non-finite entry).
  double Factorize(const StateMatrix& A, const InputMatrix& B);
  // F^-1 rhs with the factorisation of the last Factorize (meaningful only
  // when rcond > 0).
  Vector8 Solve(const Vector8& rhs) const;

  const Matrix8& F() const { return F_; }
  double rcond() const { return rcond_; }
  // Whether the last Factorize took the structured path.
  bool structured() const { return structured_; }
  // F_s = D_r F D_c of the last Factorize (for the tests' exact rcond).
  Matrix8 Equilibrated() const { return dr_.asDiagonal() * F_ * dc_.asDiagonal(); }

 private:
  bool Equilibrate();
  double FactorizeStructured();
  double FactorizeGeneral();

  Path path_;
  bool structured_ = false;
  Matrix8 F_ = Matrix8::Zero();
  Vector8 dr_ = Vector8::Ones(), dc_ = Vector8::Ones();
  Eigen::PartialPivLU<Matrix8> lu_;
  Eigen::PartialPivLU<Eigen::Matrix4d> lu4_;
  double rcond_ = 0;
};

}  // namespace trms

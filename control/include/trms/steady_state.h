// The steady-state matrix of docs/model.md step 3 (paper eq. (6)-(7)),
//
//   F = [A B; C 0]  (8x8),   (x_s, u_s) = F^-1 (rhs_x; rhs_y),
//
// factorised once per sample after equilibration: F_s = D_r F D_c with D_r
// scaling every row and then D_c every column of D_r F to a largest entry in
// [1, 2) (powers of two, so exact). F mixes units (B's entries are ~1/a7 ~ 1e4,
// C's are 1), so the reciprocal condition number of the raw F depends on the
// units; that of F_s is the structural measure step 3 needs ("F singular").
// rcond is Eigen's 1-norm estimate (PartialPivLU::rcond) of F_s. Fixed size,
// allocation-free.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>

#include "trms/model.h"

namespace trms {

class SteadyStateMatrix {
 public:
  using Matrix8 = Eigen::Matrix<double, kNx + kNu, kNx + kNu>;
  using Vector8 = Eigen::Matrix<double, kNx + kNu, 1>;

  // Builds F from A, B (C = [I_2 0]) and factorises it; returns rcond (0 when
  // F has a zero row or column or a non-finite entry).
  double Factorize(const StateMatrix& A, const InputMatrix& B);
  // F^-1 rhs with the factorisation of the last Factorize (meaningful only
  // when rcond > 0).
  Vector8 Solve(const Vector8& rhs) const;

  const Matrix8& F() const { return F_; }
  double rcond() const { return rcond_; }

 private:
  Matrix8 F_ = Matrix8::Zero();
  Vector8 dr_ = Vector8::Ones(), dc_ = Vector8::Ones();
  Eigen::PartialPivLU<Matrix8> lu_;
  double rcond_ = 0;
};

}  // namespace trms

#include "trms/steady_state.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "position_rows.h"

namespace trms {

namespace {
// 2^-e with 2^e <= m < 2^(e+1): m times it lies in [1, 2). 0 when m is 0 or
// not finite (the caller reports rcond = 0).
double InversePowerOfTwo(double m) {
  if (!(m > 0) || !std::isfinite(m)) return 0.0;
  // For a normal m with biased exponent E the result has exponent 2046 - E:
  // the bits directly, as std::ldexp(1.0, -std::ilogb(m)) would give (which
  // still takes the subnormals and the largest binade), at a fraction of its
  // cost: 16 of these at every controller sample.
  std::uint64_t bits;
  std::memcpy(&bits, &m, sizeof bits);
  const std::uint64_t e = bits >> 52;  // m > 0: no sign bit
  if (e == 0 || e > 2045) return std::ldexp(1.0, -std::ilogb(m));
  bits = (2046 - e) << 52;
  double r;
  std::memcpy(&r, &bits, sizeof r);
  return r;
}
}  // namespace

// The row scalings, then the column scalings of D_r F; false when F has a
// zero row or column or a non-finite entry.
bool SteadyStateMatrix::Equilibrate() {
  constexpr int n = kNx + kNu;
  for (int i = 0; i < n; ++i) {
    dr_(i) = InversePowerOfTwo(F_.row(i).cwiseAbs().maxCoeff());
    if (dr_(i) == 0) return false;
  }
  for (int j = 0; j < n; ++j) {
    dc_(j) = InversePowerOfTwo((dr_.asDiagonal() * F_.col(j)).cwiseAbs().maxCoeff());
    if (dc_(j) == 0) return false;
  }
  return true;
}

double SteadyStateMatrix::Factorize(const StateMatrix& A, const InputMatrix& B) {
  F_.setZero();
  F_.topLeftCorner<kNx, kNx>() = A;
  F_.topRightCorner<kNx, kNu>() = B;
  F_.bottomLeftCorner<kNy, kNx>() = StateMatrix::Identity().topRows<kNy>();
  rcond_ = 0;
  structured_ = false;
  if (!Equilibrate()) return rcond_;
  const bool position_rows = HasPositionRows(A) && B.topRows<kNy>().isZero(0);
  structured_ = path_ == Path::kAuto && position_rows;
  const double rc = structured_ ? FactorizeStructured() : FactorizeGeneral();
  rcond_ = std::isfinite(rc) ? rc : 0.0;
  return rcond_;
}

double SteadyStateMatrix::FactorizeGeneral() {
  lu_.compute(dr_.asDiagonal() * F_ * dc_.asDiagonal());
  return lu_.rcond();
}

// F_s = D_r F D_c keeps F's pattern: row 0 (1, 6, 7) has its one entry in
// column s = 2 (3, 0, 1), f = F_s(row, s). So F_s^-1's column of row 2..5 is
// [0; M_s^-1 e], and that of row j in {0, 1, 6, 7} has 1/f in row s and
// -M_s^-1 F_s(2:5, s) / f in rows 4..7; |F_s^-1|_1 is its largest column sum.
double SteadyStateMatrix::FactorizeStructured() {
  const Matrix8 Fs = dr_.asDiagonal() * F_ * dc_.asDiagonal();
  lu4_.compute(Fs.block<4, 4>(2, 4));
  // M_s^-1 a column at a time: Eigen's solve with a matrix right-hand side
  // (inverse()) takes its general blocked triangular solve even at 4x4.
  Eigen::Matrix4d P;
  for (int j = 0; j < 4; ++j) P.col(j) = lu4_.solve(Eigen::Vector4d::Unit(j));
  if (!P.allFinite()) return 0.0;
  double inv_norm = P.cwiseAbs().colwise().sum().maxCoeff();
  constexpr int kRow[4] = {0, 1, 6, 7}, kCol[4] = {2, 3, 0, 1};
  for (int k = 0; k < 4; ++k) {
    const double f = std::abs(Fs(kRow[k], kCol[k]));
    const double sum = 1.0 + (P * Fs.block<4, 1>(2, kCol[k])).cwiseAbs().sum();
    inv_norm = std::max(inv_norm, sum / f);
  }
  const double norm = Fs.cwiseAbs().colwise().sum().maxCoeff();
  return 1.0 / (norm * inv_norm);
}

SteadyStateMatrix::Vector8 SteadyStateMatrix::Solve(const Vector8& rhs) const {
  if (!structured_) {
    const Vector8 scaled = dr_.cwiseProduct(rhs);
    return dc_.cwiseProduct(lu_.solve(scaled));
  }
  // Rows 6, 7 (C x = rhs) and 0, 1 (x_2, x_3 = rhs) of F, exact; then M.
  Vector8 z;
  z << rhs(6), rhs(7), rhs(0), rhs(1), 0, 0, 0, 0;
  const Eigen::Vector4d r = rhs.segment<4>(2) - F_.block<4, 4>(2, 0) * z.head<4>();
  z.tail<4>() = dc_.tail<4>().cwiseProduct(lu4_.solve(dr_.segment<4>(2).cwiseProduct(r)));
  return z;
}

}  // namespace trms

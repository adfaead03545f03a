// Implementation detail of care.h, shared by the translation units that
// instantiate the solver: care.cc (the dynamic-size API), care_fixed.cc (the
// controller's FixedCareSolver<6, 2>) and the tests (small fixed sizes). One
// implementation, templated on the workspace: Workspace<Dynamic, Dynamic>
// allocates, Workspace<N, M> holds every buffer as a fixed-size member (no
// heap). The maths is documented in care.h. Not installed.
#pragma once

#include "trms/care.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>

#include <Eigen/SVD>

#include "lapack.h"
#include "position_rows.h"
#include "trms/errors.h"

namespace trms {
namespace care_detail {


constexpr double kEps = std::numeric_limits<double>::epsilon();
// sqrt(2) and 1/sqrt(2): the elimination solves' coordinates of the
// off-diagonal entries of a symmetric matrix (SolveLyapunovElimination).
constexpr double kRoot2 = 1.4142135623730951;
constexpr double kHalfRoot2 = 0.7071067811865476;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The outcome of one stage: a status and a message in a fixed buffer (the
// fixed-size solver must not allocate, not even for its messages).
struct Outcome {
  CareStatus status = CareStatus::kSuccess;
  char text[160] = {};
  bool ok() const { return status == CareStatus::kSuccess; }
};

inline Outcome Fail(CareStatus status, const char* format, ...) __attribute__((format(printf, 2, 3)));
inline Outcome Fail(CareStatus status, const char* format, ...) {
  Outcome o;
  o.status = status;
  va_list args;
  va_start(args, format);
  std::vsnprintf(o.text, sizeof(o.text), format, args);
  va_end(args);
  return o;
}

// DGGES selection: the generalized eigenvalue alpha / beta is in the open left
// half plane (SciPy's ordqz(sort='lhp'): infinite eigenvalues are not selected).
inline int SelectLeftHalfPlane(const double* alphar, const double* /*alphai*/, const double* beta) {
  if (*beta == 0 || *alphar == 0) return 0;
  return std::signbit(*alphar) != std::signbit(*beta) ? 1 : 0;
}

template <class Mat>
double Norm1(const Mat& a) {
  return a.cwiseAbs().colwise().sum().maxCoeff();
}

// ---------------------------------------------------------------------------
// The cold stages' spectra, by LAPACK on the workspace's buffers (no
// allocation at fixed sizes): Eigen's EigenSolver, SelfAdjointEigenSolver
// and complex JacobiSVD, instantiated for both workspaces, took the four
// stage units 63 s of compile (issue 11's build).

// The eigenvalues of the symmetric S, ascending, into ws.wr (DSYEV on the
// copy ws.T). False if DSYEV did not converge.
template <class Ws>
bool SymmetricEigenvalues(Ws& ws, const typename Ws::MatN& S) {
  const int n = ws.n;
  ws.T = S;
  int info = 0;
  dsyev_("N", "L", &n, ws.T.data(), &n, ws.wr.data(), ws.work.data(), &ws.lwork, &info, 1, 1);
  return info == 0;
}

// The eigenvalues of the square a into ws.wr + i ws.wi (DGEES without Schur
// vectors on the copy ws.T; complex pairs adjacent, positive imaginary part
// first). False if the QR iteration did not converge.
template <class Ws>
bool GeneralEigenvalues(Ws& ws, const typename Ws::MatN& a) {
  const int n = ws.n;
  ws.T = a;
  int sdim = 0, info = 0, one = 1;
  double vs_dummy = 0;
  dgees_("N", "N", nullptr, &n, ws.T.data(), &n, &sdim, ws.wr.data(), ws.wi.data(), &vs_dummy,
         &one, ws.work.data(), &ws.lwork, ws.bwork.data(), &info, 1, 1);
  return info == 0;
}

// The smallest singular value of the complex n x (n + m) matrix
// [A - lambda I, B], from its real form [[Mr, -Mi], [Mi, Mr]] (2n x 2(n + m),
// built in ws.H's storage: (2n + m)^2 >= 4n(n + m)), whose singular values
// are the complex matrix's, each twice (DGESVD, values into ws.alphar).
// NaN if DGESVD did not converge.
template <class Ws>
double PbhSmallestSingularValue(Ws& ws, std::complex<double> lambda) {
  const int n = ws.n, m = ws.m, rows = 2 * n, cols = 2 * (n + m);
  Eigen::Map<Eigen::MatrixXd> R(ws.H.data(), rows, cols);
  R.setZero();
  for (int half = 0; half < 2; ++half) {
    auto Mr = R.block(half * n, half * (n + m), n, n + m);
    Mr.leftCols(n) = ws.A;
    Mr.leftCols(n).diagonal().array() -= lambda.real();
    Mr.rightCols(m) = ws.B;
  }
  R.block(n, 0, n, n).diagonal().setConstant(-lambda.imag());   // Mi
  R.block(0, n + m, n, n).diagonal().setConstant(lambda.imag());  // -Mi
  int info = 0, one = 1;
  double dummy = 0;
  dgesvd_("N", "N", &rows, &cols, R.data(), &rows, ws.alphar.data(), &dummy, &one, &dummy, &one,
          ws.work.data(), &ws.lwork, &info, 1, 1);
  return info == 0 ? ws.alphar(rows - 1) : kNaN;
}

// ---------------------------------------------------------------------------
// Input checks (care.h "Checks"). On success ws.Q and ws.R are symmetrised and
// ws.r_llt holds the Cholesky factor of R.
template <class Ws>
Outcome Validate(Ws& ws, const CareOptions& options) {
  if (!ws.A.allFinite()) return Fail(CareStatus::kNonFiniteInput, "A has a NaN or Inf entry");
  if (!ws.B.allFinite()) return Fail(CareStatus::kNonFiniteInput, "B has a NaN or Inf entry");
  if (!ws.Q.allFinite()) return Fail(CareStatus::kNonFiniteInput, "Q has a NaN or Inf entry");
  if (!ws.R.allFinite()) return Fail(CareStatus::kNonFiniteInput, "R has a NaN or Inf entry");

  const double r_max = ws.R.cwiseAbs().maxCoeff();
  const double r_asym = (ws.R - ws.R.transpose()).cwiseAbs().maxCoeff();
  if (r_asym > options.symmetry_tolerance * r_max) {
    return Fail(CareStatus::kRNotPositiveDefinite,
                "R is not symmetric: max|R - R'| = %.3g > %.3g max|R|", r_asym,
                options.symmetry_tolerance);
  }
  ws.R = 0.5 * (ws.R + ws.R.transpose()).eval();
  ws.r_llt.compute(ws.R);
  if (r_max == 0 || ws.r_llt.info() != Eigen::Success) {
    return Fail(CareStatus::kRNotPositiveDefinite,
                "R is not positive definite (its Cholesky factorisation fails)");
  }

  const double q_max = ws.Q.cwiseAbs().maxCoeff();
  const double q_asym = (ws.Q - ws.Q.transpose()).cwiseAbs().maxCoeff();
  if (q_asym > options.symmetry_tolerance * q_max) {
    return Fail(CareStatus::kQNotSymmetricPsd,
                "Q is not symmetric: max|Q - Q'| = %.3g > %.3g max|Q|", q_asym,
                options.symmetry_tolerance);
  }
  ws.Q = 0.5 * (ws.Q + ws.Q.transpose()).eval();
  // The fixed solver sees the same Q at every sample: the eigenvalue check is
  // done once per distinct Q.
  if (ws.q_checked_valid && ws.Q == ws.q_checked) return Outcome();
  if (q_max > 0) {
    if (!SymmetricEigenvalues(ws, ws.Q)) {
      return Fail(CareStatus::kNumericalFailure, "the eigenvalues of Q did not converge");
    }
    const double lambda_min = ws.wr(0);
    const double lambda_abs = ws.wr.head(ws.n).cwiseAbs().maxCoeff();
    // Symmetric eigenvalues are computed to about eps ||Q||_2; the default
    // tolerance (1e-11) leaves room for the rounding of a PSD Q such as C'C.
    if (lambda_min < -options.q_psd_tolerance * lambda_abs) {
      return Fail(CareStatus::kQNotSymmetricPsd,
                  "Q is not positive semidefinite: smallest eigenvalue %.6g (largest |.| %.6g)",
                  lambda_min, lambda_abs);
    }
  }
  ws.q_checked = ws.Q;
  ws.q_checked_valid = true;
  return Outcome();
}

// ---------------------------------------------------------------------------
// Relative residual of ws.X with gain ws.K (care.h). Leaves XB = X B and
// T2 = X B R^-1 B' X.
template <class Ws>
double Residual(Ws& ws) {
  ws.XB.noalias() = ws.X * ws.B;
  ws.T1.noalias() = ws.A.transpose() * ws.X;  // A'X (X symmetric: XA = (A'X)')
  ws.T2.noalias() = ws.XB * ws.K;             // X B R^-1 B' X
  ws.T3 = ws.T1 + ws.T1.transpose() - ws.T2 + ws.Q;
  const double denominator = ws.Q.norm() + 2.0 * ws.T1.norm() + ws.T2.norm();
  const double r = ws.T3.norm();
  ws.residual = denominator > 0 ? r / denominator : r;
  return ws.residual;
}

template <class Ws>
void ComputeGain(Ws& ws) {
  ws.K.noalias() = ws.B.transpose() * ws.X;
  ws.r_llt.solveInPlace(ws.K);
}

// ---------------------------------------------------------------------------
// Robust path, steps 1-5 of care.h: writes ws.X (symmetric).
template <class Ws>
Outcome SchurSolve(Ws& ws, const CareOptions& options) {
  const int n = ws.n, m = ws.m, n2 = 2 * ws.n, p = 2 * ws.n + ws.m;

  // 1. The extended pencil H - s J.
  ws.H.setZero();
  ws.H.topLeftCorner(n, n) = ws.A;
  ws.H.block(0, n2, n, m) = ws.B;
  ws.H.block(n, 0, n, n) = -ws.Q;
  ws.H.block(n, n, n, n) = -ws.A.transpose();
  ws.H.block(n2, n, m, n) = ws.B.transpose();
  ws.H.block(n2, n2, m, m) = ws.R;
  ws.J.setZero();
  ws.J.diagonal().head(n2).setOnes();

  // 2. Balancing. DGEBAL does not ignore the diagonal, so it is removed from
  // |H| + |J| first (SciPy does the same); the scaling s it returns is then
  // made symplectic, diag(D, D^-1, s_R), so that the balanced pencil is still
  // Hamiltonian and X transforms back as X = D Xb D. J's only nonzeros are on
  // its diagonal, which a diagonal similarity leaves unchanged.
  ws.scale.setOnes();
  if (options.balance) {
    ws.Mb = ws.H.cwiseAbs() + ws.J.cwiseAbs();
    ws.Mb.diagonal().setZero();
    int ilo = 0, ihi = 0, info = 0;
    dgebal_("S", &p, ws.Mb.data(), &p, &ilo, &ihi, ws.scale.data(), &info, 1);
    if (info != 0) return Fail(CareStatus::kNumericalFailure, "DGEBAL failed (info %d)", info);
    for (int i = 0; i < n; ++i) {
      // nearbyint rounds half to even, as NumPy's round in SciPy.
      const double e = std::nearbyint((std::log2(ws.scale(n + i)) - std::log2(ws.scale(i))) / 2);
      ws.scale(i) = std::ldexp(1.0, static_cast<int>(e));
      ws.scale(n + i) = std::ldexp(1.0, -static_cast<int>(e));
    }
    for (int j = 0; j < p; ++j) {
      for (int i = 0; i < p; ++i) ws.H(i, j) *= ws.scale(i) / ws.scale(j);
    }
  }

  // 3. Deflate the R columns: Qf' [H(:, 2n:)] = [*; 0], and the last 2n rows
  // of Qf' applied to the first 2n columns leave a regular 2n x 2n pencil.
  {
    ws.Qf.setZero();
    ws.Qf.leftCols(m) = ws.H.rightCols(m);
    int info = 0;
    dgeqrf_(&p, &m, ws.Qf.data(), &p, ws.tau.data(), ws.work.data(), &ws.lwork, &info);
    if (info != 0) return Fail(CareStatus::kNumericalFailure, "DGEQRF failed (info %d)", info);
    dorgqr_(&p, &p, &m, ws.Qf.data(), &p, ws.tau.data(), ws.work.data(), &ws.lwork, &info);
    if (info != 0) return Fail(CareStatus::kNumericalFailure, "DORGQR failed (info %d)", info);
    ws.Hd.noalias() = ws.Qf.rightCols(n2).transpose() * ws.H.leftCols(n2);
    ws.Jd = ws.Qf.block(0, m, n2, n2).transpose();  // J(0:2n, 0:2n) = I
  }

  // 4. Ordered QZ: the n stable generalized eigenvalues first.
  {
    int sdim = 0, info = 0, one = 1;
    double vsl_dummy = 0;
    dgges_("N", "V", "S", &SelectLeftHalfPlane, &n2, ws.Hd.data(), &n2, ws.Jd.data(), &n2, &sdim,
           ws.alphar.data(), ws.alphai.data(), ws.beta.data(), &vsl_dummy, &one, ws.Z.data(), &n2,
           ws.work.data(), &ws.lwork, ws.bwork.data(), &info, 1, 1, 1);
    if (info > 0 && info <= n2 + 1) {
      return Fail(CareStatus::kNumericalFailure, "the QZ iteration (DGGES) failed (info %d)", info);
    }
    if (info == n2 + 2 || info == n2 + 3) {
      return Fail(CareStatus::kNoStabilizingSolution,
                  "the stable and unstable Hamiltonian eigenvalues cannot be separated reliably "
                  "(DGGES info %d): eigenvalues on or too near the imaginary axis",
                  info);
    }
    if (info != 0) return Fail(CareStatus::kNumericalFailure, "DGGES failed (info %d)", info);
    if (sdim != n) {
      return Fail(CareStatus::kNoStabilizingSolution,
                  "the Hamiltonian pencil has %d eigenvalues in the open left half plane, %d "
                  "needed: eigenvalues on or near the imaginary axis",
                  sdim, n);
    }
  }

  // 5. X = U2 U1^-1, i.e. U1' X' = U2'.
  ws.U1t = ws.Z.topLeftCorner(n, n).transpose();
  ws.U2t = ws.Z.block(n, 0, n, n).transpose();
  ws.u1_lu.compute(ws.U1t);
  const double rcond = ws.u1_lu.rcond();
  if (!(rcond >= kEps)) {
    return Fail(CareStatus::kNumericalFailure,
                "the stable subspace basis U1 is singular (rcond %.3g): no finite solution", rcond);
  }
  ws.T1 = ws.u1_lu.solve(ws.U2t);
  ws.X = ws.T1.transpose();
  // U1'U2 is symmetric for a Lagrangian (stable) subspace; far from it the
  // computed subspace mixes in eigenvalues near the axis (Laub, Thm. 5).
  ws.Usym.noalias() = ws.U1t * ws.Z.block(n, 0, n, n);
  const double sym_norm = Norm1(ws.Usym);
  ws.T1 = ws.Usym - ws.Usym.transpose();
  const double asym = Norm1(ws.T1);
  const double spacing_1000 = std::nextafter(1000.0, 2000.0) - 1000.0;
  if (asym > std::max(spacing_1000, 0.1 * sym_norm)) {
    return Fail(CareStatus::kNoStabilizingSolution,
                "U1'U2 is not symmetric (%.3g of %.3g): Hamiltonian eigenvalues too close to the "
                "imaginary axis",
                asym, sym_norm);
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) ws.X(i, j) *= ws.scale(i) * ws.scale(j);
  }
  ws.T1 = ws.X.transpose();
  ws.X = 0.5 * (ws.X + ws.T1);
  if (!ws.X.allFinite()) return Fail(CareStatus::kNumericalFailure, "X is not finite");
  return Outcome();
}

// Gaussian elimination with partial pivoting, in place, on the column-major
// K x K matrix a and right-hand side b (solution in b): the fixed-size
// Lyapunov solve of SolveLyapunov. A pivot below K eps max|a| means a
// (numerically) singular operator: Ac has eigenvalues lambda_i + lambda_j = 0,
// so the gain is not stabilising; returns false. The controller spends about
// a quarter of its time here (K = 18), so on x86-64 GCC also compiles an
// AVX2/FMA clone that the loader picks when the processor has it (the same
// operations; FMA rounds differently in the last bits).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define TRMS_KERNEL_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define TRMS_KERNEL_CLONES
#endif
template <int K>
TRMS_KERNEL_CLONES bool EliminateInPlace(double* a_data, double* b) {
  auto a = [a_data](int i, int j) -> double& { return a_data[j * K + i]; };
  // Eigen's packet max: GCC leaves a plain std::max loop scalar (a max
  // reduction is not reassociated without -ffast-math), a chain of K^2
  // dependent maxes that perf put at ~20 % of the K = 18 elimination.
  const double amax = Eigen::Map<const Eigen::Array<double, K * K, 1>>(a_data).abs().maxCoeff();
  const double tiny = K * kEps * amax;
  for (int k = 0; k < K; ++k) {
    int piv = k;
    double big = std::abs(a(k, k));
    for (int i = k + 1; i < K; ++i) {
      if (std::abs(a(i, k)) > big) {
        big = std::abs(a(i, k));
        piv = i;
      }
    }
    if (!(big > tiny)) return false;
    if (piv != k) {
      for (int j = k; j < K; ++j) std::swap(a(k, j), a(piv, j));
      std::swap(b[k], b[piv]);
    }
    const double inv = 1.0 / a(k, k);
    for (int i = k + 1; i < K; ++i) a(i, k) *= inv;
    for (int j = k + 1; j < K; ++j) {
      const double akj = a(k, j);
      if (akj == 0) continue;
      for (int i = k + 1; i < K; ++i) a(i, j) -= a(i, k) * akj;
    }
    const double bk = b[k];
    for (int i = k + 1; i < K; ++i) b[i] -= a(i, k) * bk;
  }
  // Back substitution down the columns (contiguous, vectorised).
  for (int j = K - 1; j >= 0; --j) {
    b[j] /= a(j, j);
    const double bj = b[j];
    for (int i = 0; i < j; ++i) b[i] -= a(i, j) * bj;
  }
  return true;
}

// ---------------------------------------------------------------------------
// Lyapunov equation Ac' X + X Ac = -W for the Newton step; writes ws.X.
// Return false when the equation is (numerically) singular: Ac has
// eigenvalues lambda_i + lambda_j ~ 0, so the gain is not stabilising.

// Fixed n, by elimination: the operator on symmetric matrices as an
// n(n+1)/2 square linear system. The controller's path before issue 11; kept
// for BM_LyapunovSolve6Elimination and the tests that compare both solves.
template <class Ws>
bool SolveLyapunovElimination(Ws& ws) {
  static_assert(Ws::kS != kDyn, "the elimination solve is for fixed sizes");
  constexpr int n = Ws::kN;
  // The basis E_ii, (E_ij + E_ji)/sqrt(2) (i > j) is orthonormal, so the
  // system's condition number is that of the operator itself; Gaussian
  // elimination with partial pivoting. The cost grows as n^6, hence N <= 12.
  constexpr int kS = Ws::kS;
  auto index = [](int i, int j) {  // i >= j, column-major lower triangle
    return j * n - j * (j - 1) / 2 + (i - j);
  };
  // Column (i, j) of L is the coordinate vector of Ac'E + E Ac, E the basis
  // matrix (i, j). With u = (row i of Ac)', Ac' e_i e_j' + e_j e_i' Ac =
  // u e_j' + e_j u', whose (p, j) and (j, p) entries are u_p (2 u_j at
  // (j, j)); in coordinates (off-diagonal entries times sqrt(2)) that is
  // sqrt(2) u_p at (max(p, j), min(p, j)) and 2 u_j at (j, j).
  ws.L.setZero();
  for (int j = 0; j < n; ++j) {
    for (int i = j; i < n; ++i) {
      const int col = index(i, j);
      const double c = i == j ? 1.0 : 1.0 / kRoot2;
      auto add_pair = [&](int row_of_ac, int at) {
        for (int p = 0; p < n; ++p) {
          const double u = c * ws.Ac(row_of_ac, p);
          if (p == at) {
            ws.L(index(at, at), col) += 2.0 * u;
          } else {
            ws.L(p > at ? index(p, at) : index(at, p), col) += kRoot2 * u;
          }
        }
      };
      add_pair(i, j);
      if (i != j) add_pair(j, i);
    }
  }
  for (int l = 0; l < n; ++l) {
    ws.rhs(index(l, l)) = -ws.W(l, l);
    for (int k = l + 1; k < n; ++k) ws.rhs(index(k, l)) = -kRoot2 * ws.W(k, l);
  }
  if (!EliminateInPlace<kS>(ws.L.data(), ws.rhs.data())) return false;
  for (int l = 0; l < n; ++l) {
    ws.X(l, l) = ws.rhs(index(l, l));
    for (int k = l + 1; k < n; ++k) ws.X(k, l) = ws.X(l, k) = ws.rhs(index(k, l)) / kRoot2;
  }
  return true;
}

// Fixed n >= 4 whose Ac has the unit rows e_2', e_3' on top: a second-order
// system whose first two states (positions) have states 2 and 3 as their
// derivatives, as the TRMS's linearisation at every sample (B has no input in
// those rows, so Ac = A - B K keeps them). With X = [X11 X12; X12' X22] (the 2
// positions, then m = n - 2 states) and Ac = [0 S; G H], S = [I 0], the
// equation's (1,2) block reads X11 S + P = -W12, P = G'X22 + X12 H, so
//   X11 = -(W12 + P)(:, 0:2)
// follows from X12 and X22. These 2m + m(m+1)/2 unknowns solve the remaining
// 2(m - 2) entries of the (1,2) block, the symmetry of X11 (1 equation), the
// (1,1) block G'X12' + X12 G = -W11 (3) and the (2,2) block
// S'X12 + X12'S + H'X22 + X22 H = -W22 (m(m+1)/2): for n = 6, 18 unknowns
// instead of the 21 of SolveLyapunovElimination, (18/21)^3 = 0.63 of its
// elimination's flops. X11 is determined by the rest, so this system is
// singular exactly when the full operator is. Coordinates as there: sqrt(2)
// times the off-diagonal entries of X, and each equation of an off-diagonal
// entry of the full equation times sqrt(2).
template <class Ws>
bool SolveLyapunovSecondOrder(Ws& ws) {
  constexpr int n = Ws::kN;
  static_assert(Ws::kS != kDyn && n >= 4, "the second-order solve is for fixed n >= 4");
  constexpr int m = n - 2;
  constexpr int K = 2 * m + m * (m + 1) / 2;
  double* a = ws.L.data();  // K x K, column-major, in L's storage
  double* b = ws.rhs.data();
  std::fill(a, a + K * K, 0.0);
  auto y_index = [](int i, int c) { return 2 * c + i; };  // X12(i, c)
  auto z_index = [](int r, int c) {                       // X22(r, c), lower triangle
    if (r < c) std::swap(r, c);
    return 2 * m + c * m - c * (c - 1) / 2 + (r - c);
  };
  auto G = [&ws](int l, int i) { return ws.Ac(2 + l, i); };
  auto H = [&ws](int l, int c) { return ws.Ac(2 + l, 2 + c); };
  int row = 0;
  double scale = 1;  // of the current equation
  auto add_y = [&](int i, int c, double coef) { a[y_index(i, c) * K + row] += scale * kHalfRoot2 * coef; };
  auto add_z = [&](int r, int c, double coef) {
    a[z_index(r, c) * K + row] += scale * (r == c ? coef : kHalfRoot2 * coef);
  };
  auto add_p = [&](int i, int c, double sign) {  // P(i, c) = sum_l G(l,i) X22(l,c) + X12(i,l) H(l,c)
    for (int l = 0; l < m; ++l) {
      add_z(l, c, sign * G(l, i));
      add_y(i, l, sign * H(l, c));
    }
  };
  // The (1,2) block's entries right of X11 S.
  scale = kRoot2;
  for (int c = 2; c < m; ++c) {
    for (int i = 0; i < 2; ++i, ++row) {
      add_p(i, c, 1);
      b[row] = -scale * ws.W(i, 2 + c);
    }
  }
  // X11 symmetric: P(1,0) - P(0,1) = W12(0,1) - W12(1,0).
  scale = 1;
  add_p(1, 0, 1);
  add_p(0, 1, -1);
  b[row++] = ws.W(0, 3) - ws.W(1, 2);
  // The (1,1) block: Q + Q' = -W11, Q = X12 G.
  for (int j = 0; j < 2; ++j) {
    for (int i = j; i < 2; ++i, ++row) {
      scale = i == j ? 1.0 : kRoot2;
      for (int l = 0; l < m; ++l) {
        add_y(i, l, G(l, j));
        add_y(j, l, G(l, i));
      }
      b[row] = -scale * ws.W(i, j);
    }
  }
  // The (2,2) block, entry (r, c), r >= c.
  for (int c = 0; c < m; ++c) {
    for (int r = c; r < m; ++r, ++row) {
      scale = r == c ? 1.0 : kRoot2;
      if (r < 2) add_y(r, c, 1);  // (S'X12)(r, c)
      if (c < 2) add_y(c, r, 1);  // (X12'S)(r, c)
      for (int l = 0; l < m; ++l) {
        add_z(l, c, H(l, r));
        add_z(r, l, H(l, c));
      }
      b[row] = -scale * ws.W(2 + r, 2 + c);
    }
  }
  if (!EliminateInPlace<K>(a, b)) return false;
  for (int c = 0; c < m; ++c) {
    for (int i = 0; i < 2; ++i) ws.X(i, 2 + c) = ws.X(2 + c, i) = kHalfRoot2 * b[y_index(i, c)];
    for (int r = c; r < m; ++r) {
      const double v = b[z_index(r, c)];
      ws.X(2 + r, 2 + c) = ws.X(2 + c, 2 + r) = r == c ? v : kHalfRoot2 * v;
    }
  }
  double M[2][2];
  for (int i = 0; i < 2; ++i) {
    for (int c = 0; c < 2; ++c) {
      double p = 0;
      for (int l = 0; l < m; ++l) p += G(l, i) * ws.X(2 + l, 2 + c) + ws.X(i, 2 + l) * H(l, c);
      M[i][c] = -ws.W(i, 2 + c) - p;
    }
  }
  ws.X(0, 0) = M[0][0];
  ws.X(1, 1) = M[1][1];
  ws.X(0, 1) = ws.X(1, 0) = 0.5 * (M[0][1] + M[1][0]);
  return true;
}

// Solves T'Y + Y T = C for Y (n x n, fixed size) with T upper
// quasi-triangular (real Schur form: 1x1 blocks and 2x2 blocks of complex
// pairs, marked by a nonzero subdiagonal) and C symmetric; Y is symmetric.
// Block (I, J), I >= J, in the order J = 0.., I = J.. (every block it needs
// is then known, the upper ones by symmetry):
//   T_II' Y_IJ + Y_IJ T_JJ = C_IJ - sum_{K<I} T_KI' Y_KJ - sum_{K<J} Y_IK T_KJ,
// a 1, 2 or 4 unknown system solved by elimination with partial pivoting. A
// pivot below 2 n(n+1)/2 eps max|T| (the elimination solve's threshold for
// its operator, whose entries are up to 2 max|Ac|) means eigenvalues with
// lambda_i + lambda_j ~ 0: returns false. Hand-written rather than LAPACK's
// DTRSYL: for n = 6 DTRSYL's per-call and per-block overhead (DLAMCH,
// DLANGE, DLASY2/DLALN2) costs more than the solve (BM_LyapunovSolve6*).
template <class MatT, class MatY>
bool QuasiTriangularLyapunov(const MatT& T, const MatY& C, MatY* Y_out) {
  constexpr int n = MatT::RowsAtCompileTime;
  static_assert(n != kDyn, "fixed sizes");
  MatY& Y = *Y_out;
  const double tiny = 2.0 * (n * (n + 1) / 2) * kEps * T.cwiseAbs().maxCoeff();
  int start[n], size[n], blocks = 0;
  for (int i = 0; i < n;) {
    const int s = (i + 1 < n && T(i + 1, i) != 0) ? 2 : 1;
    start[blocks] = i;
    size[blocks++] = s;
    i += s;
  }
  for (int bj = 0; bj < blocks; ++bj) {
    const int j0 = start[bj], q = size[bj];
    for (int bi = bj; bi < blocks; ++bi) {
      const int i0 = start[bi], p = size[bi];
      // Right-hand side of the block, column-major: r[a + p b] for (i0 + a, j0 + b).
      double r[4];
      for (int b = 0; b < q; ++b) {
        for (int a = 0; a < p; ++a) {
          const int row = i0 + a, col = j0 + b;
          double v = C(row, col);
          for (int k = 0; k < i0; ++k) v -= T(k, row) * Y(k, col);
          for (int k = 0; k < j0; ++k) v -= Y(row, k) * T(k, col);
          r[a + p * b] = v;
        }
      }
      // The block operator I_q (x) T_II' + T_JJ' (x) I_p, column-major:
      // g[e + m u] is the coefficient of unknown u = Y(i0 + au, j0 + bu) in
      // the equation e of entry (i0 + ae, j0 + be).
      const int m = p * q;
      double g[16];
      for (int u = 0; u < m; ++u) {
        const int au = u % p, bu = u / p;
        for (int e = 0; e < m; ++e) {
          const int ae = e % p, be = e / p;
          double v = 0;
          if (be == bu) v += T(i0 + au, i0 + ae);  // (T_II' Y)(ae, be)
          if (ae == au) v += T(j0 + bu, j0 + be);  // (Y T_JJ)(ae, be)
          g[e + m * u] = v;
        }
      }
      for (int k = 0; k < m; ++k) {
        int piv = k;
        for (int i = k + 1; i < m; ++i) {
          if (std::abs(g[i + m * k]) > std::abs(g[piv + m * k])) piv = i;
        }
        if (!(std::abs(g[piv + m * k]) > tiny)) return false;
        if (piv != k) {
          for (int c = k; c < m; ++c) std::swap(g[k + m * c], g[piv + m * c]);
          std::swap(r[k], r[piv]);
        }
        for (int i = k + 1; i < m; ++i) {
          const double f = g[i + m * k] / g[k + m * k];
          for (int c = k + 1; c < m; ++c) g[i + m * c] -= f * g[k + m * c];
          r[i] -= f * r[k];
        }
      }
      for (int k = m - 1; k >= 0; --k) {
        double v = r[k];
        for (int c = k + 1; c < m; ++c) v -= g[k + m * c] * r[c];
        r[k] = v / g[k + m * k];
      }
      for (int b = 0; b < q; ++b) {
        for (int a = 0; a < p; ++a) Y(i0 + a, j0 + b) = Y(j0 + b, i0 + a) = r[a + p * b];
      }
    }
  }
  return true;
}

// Fixed n, by Bartels-Stewart: Ac = U T U' (Eigen's RealSchur, fixed-size
// members: no heap), T'Y + Y T = -U'WU by QuasiTriangularLyapunov, X = U Y U'.
template <class Ws>
bool SolveLyapunovBartelsStewart(Ws& ws) {
  static_assert(Ws::kS != kDyn, "the fixed-size Schur solve");
  ws.schur.compute(ws.Ac, /*computeU=*/true);
  if (ws.schur.info() != Eigen::Success) return false;
  const auto& U = ws.schur.matrixU();
  ws.T2.noalias() = ws.W * U;
  ws.T1.noalias() = -U.transpose() * ws.T2;
  if (!QuasiTriangularLyapunov(ws.schur.matrixT(), ws.T1, &ws.T3)) return false;
  ws.T2.noalias() = U * ws.T3;
  ws.X.noalias() = ws.T2 * U.transpose();
  ws.T1 = ws.X.transpose();
  ws.X = 0.5 * (ws.X + ws.T1);
  return true;
}

// The Newton step's solve. Fixed n: the elimination, measured twice as fast
// as Bartels-Stewart for n = 6 (BM_LyapunovSolve6*: Eigen's real Schur form
// alone costs more than the 21 x 21 elimination) and more accurate on the
// TRMS's badly scaled Ac (a smaller residual in the same benchmark); its
// 18-unknown form when Ac has the second-order structure (the TRMS's always).
template <class Ws>
bool SolveLyapunov(Ws& ws) {
  if constexpr (Ws::kS != kDyn) {
    if constexpr (Ws::kN >= 4) {
      if (HasPositionRows(ws.Ac)) return SolveLyapunovSecondOrder(ws);
    }
    return SolveLyapunovElimination(ws);
  } else {
    // Dynamic n: Bartels-Stewart. Ac = U T U' (DGEES), then T'Y + Y T = -U'WU
    // (DTRSYL), X = U Y U'.
    const int n = ws.n;
    ws.T = ws.Ac;
    int sdim = 0, info = 0;
    dgees_("V", "N", nullptr, &n, ws.T.data(), &n, &sdim, ws.wr.data(), ws.wi.data(),
           ws.U.data(), &n, ws.work.data(), &ws.lwork, ws.bwork.data(), &info, 1, 1);
    if (info != 0) return false;
    ws.T2.noalias() = ws.W * ws.U;
    ws.T1.noalias() = -ws.U.transpose() * ws.T2;
    double scale = 1;
    const int isgn = 1;
    dtrsyl_("T", "N", &isgn, &n, &n, ws.T.data(), &n, ws.T.data(), &n, ws.T1.data(), &n, &scale,
            &info, 1, 1);
    // info = 1: Ac and -Ac' have (nearly) common eigenvalues, the equation is
    // singular and DTRSYL perturbed it.
    if (info != 0 || !(scale > 0)) return false;
    ws.T2.noalias() = ws.U * ws.T1;
    ws.T3.noalias() = ws.T2 * ws.U.transpose();
    ws.X = ws.T3 / scale;
    ws.T1 = ws.X.transpose();
    ws.X = 0.5 * (ws.X + ws.T1);
    return true;
  }
}

// Newton-Kleinman from X0 (care.h). Leaves X, K and the residual of X.
template <class Ws, class MatX0>
Outcome NewtonKleinman(Ws& ws, const MatX0& X0, const CareOptions& options, int* iterations) {
  ws.T1 = X0.transpose();
  ws.X = 0.5 * (X0 + ws.T1);
  ComputeGain(ws);
  double change = kNaN;
  for (int k = 1; k <= options.max_newton_iterations; ++k) {
    ws.Ac.noalias() = ws.A - ws.B * ws.K;
    ws.XB.noalias() = ws.X * ws.B;
    ws.W = ws.Q;
    ws.W.noalias() += ws.XB * ws.K;  // Q + K'RK = Q + X B R^-1 B' X
    ws.X_prev = ws.X;
    if (!SolveLyapunov(ws)) {
      return Fail(CareStatus::kNumericalFailure,
                  "Newton step %d: the Lyapunov equation is singular (the gain is not "
                  "stabilising)",
                  k);
    }
    *iterations = k;
    if (!ws.X.allFinite()) {
      return Fail(CareStatus::kNumericalFailure, "Newton step %d: X is not finite", k);
    }
    ComputeGain(ws);
    const double x_norm = ws.X.norm();
    change = (ws.X - ws.X_prev).norm() / (x_norm > 0 ? x_norm : 1.0);
    const double residual = Residual(ws);
    if (change <= options.newton_tolerance || residual <= options.newton_tolerance) {
      return Outcome();
    }
  }
  return Fail(CareStatus::kNumericalFailure,
              "Newton-Kleinman did not converge in %d steps (relative change %.3g, residual %.3g)",
              options.max_newton_iterations, change, ws.residual);
}

// Newton refinement of the Schur solution (Kenney, Laub, Wette 1989, "Error
// bounds for Newton refinement of solutions to algebraic Riccati equations"):
// the Schur X is stabilising, so a Newton step from it is well defined, and
// it removes most of the error the subspace computation leaves when the
// problem is ill-conditioned (e.g. one input driving many states). A step is
// kept only when it lowers the residual; refinement stops below 16 eps or when
// a step gains less than a factor 2. Leaves X, K and the residual of X.
template <class Ws>
void Refine(Ws& ws, const CareOptions& options) {
  ComputeGain(ws);
  double residual = Residual(ws);
  for (int k = 0; k < options.max_refinement_steps && residual > 16 * kEps; ++k) {
    ws.X_prev = ws.X;
    ws.Ac.noalias() = ws.A - ws.B * ws.K;
    ws.W = ws.Q;
    ws.W.noalias() += ws.XB * ws.K;  // XB from Residual
    const bool solved = SolveLyapunov(ws) && ws.X.allFinite();
    double refined = std::numeric_limits<double>::infinity();
    if (solved) {
      ComputeGain(ws);
      refined = Residual(ws);
    }
    if (!(refined < residual)) {  // no gain: back to the previous X
      ws.X = ws.X_prev;
      ComputeGain(ws);
      Residual(ws);
      return;
    }
    const bool slow = refined > 0.5 * residual;
    residual = refined;
    if (slow) return;
  }
}

// ---------------------------------------------------------------------------
// The stabilising check by the eigenvalues of Ac = A - BK (fills
// ws.closed_loop), for when the Lyapunov certificate of Finish does not apply.
template <class Ws>
Outcome CheckClosedLoopEigenvalues(Ws& ws) {
  if (!GeneralEigenvalues(ws, ws.Ac)) {
    return Fail(CareStatus::kNumericalFailure, "the closed-loop eigenvalues did not converge");
  }
  for (int i = 0; i < ws.n; ++i) ws.closed_loop(i) = {ws.wr(i), ws.wi(i)};
  const double max_real = ws.wr.head(ws.n).maxCoeff();
  // Eigenvalues carry an error of about eps ||Ac|| (more when ill
  // conditioned); an uncontrollable mode on the imaginary axis comes out
  // with Re ~ +-1e-16 ||Ac|| and must not pass as stable. (n is left out of
  // the margin: CAREX 20 has ||Ac|| ~ 6e11 and a stable mode at -0.016.)
  const double margin = 10.0 * kEps * ws.Ac.norm();
  if (!(max_real < -margin)) {
    return Fail(CareStatus::kNoStabilizingSolution,
                "the solution is not stabilising: max Re eig(A - BK) = %.6g (needed < %.3g)",
                max_real, -margin);
  }
  return Outcome();
}

// Cholesky's test of the symmetric S (its lower triangle): every pivot > 0,
// NaN failing. Fixed sizes run it written out for the size: Eigen's LLT
// takes its general unblocked loops at 6x6, ~4 % of the fig4 loop for the
// two tests at every solve; dynamic sizes use the LLT workspace *llt.
template <class Mat, class Llt>
bool PositiveDefinite(const Mat& S, Llt* llt) {
  constexpr int n = Mat::RowsAtCompileTime;
  if constexpr (n == kDyn) {
    llt->compute(S);
    return llt->info() == Eigen::Success;
  } else {
    double L[n][n];
    for (int j = 0; j < n; ++j) {
      double d = S(j, j);
      for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k];
      if (!(d > 0)) return false;
      L[j][j] = std::sqrt(d);
      const double inv = 1.0 / L[j][j];
      for (int i = j + 1; i < n; ++i) {
        double v = S(i, j);
        for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k];
        L[i][j] = v * inv;
      }
    }
    return true;
  }
}

// ---------------------------------------------------------------------------
// Gain, residual and the stabilising check of a candidate ws.X.
// want_eigenvalues: fill ws.closed_loop (the dynamic result reports them);
// otherwise a Lyapunov certificate is tried first: X > 0 and
// -(Ac'X + X Ac) > 0 prove Ac Hurwitz (Lyapunov's theorem), both by Cholesky.
// The eigenvalues of Ac are only computed when the certificate does not apply
// (e.g. Q singular).
template <class Ws>
Outcome Finish(Ws& ws, const CareOptions& options, bool residual_known, bool want_eigenvalues) {
  if (!residual_known) {
    ComputeGain(ws);
    Residual(ws);
  }
  if (!ws.K.allFinite() || !std::isfinite(ws.residual)) {
    return Fail(CareStatus::kNumericalFailure, "the gain or the residual is not finite");
  }
  ws.Ac.noalias() = ws.A - ws.B * ws.K;
  bool certified = false;
  if (!want_eigenvalues && PositiveDefinite(ws.X, &ws.x_llt)) {
    ws.T1.noalias() = ws.Ac.transpose() * ws.X;
    ws.W = -(ws.T1 + ws.T1.transpose());
    // A margin above the rounding of W = -(Ac'X + X Ac), so that a pass is
    // a proof: each entry is computed to about n eps ||Ac|| ||X||.
    const double margin = 100.0 * ws.n * kEps * 2.0 * ws.T1.norm();
    ws.W.diagonal().array() -= margin;
    certified = PositiveDefinite(ws.W, &ws.w_llt);
  }
  if (!certified) {
    const Outcome o = CheckClosedLoopEigenvalues(ws);
    if (!o.ok()) return o;
  }
  if (!(ws.residual <= options.max_relative_residual)) {
    return Fail(CareStatus::kNumericalFailure, "relative residual %.3g > %.3g", ws.residual,
                options.max_relative_residual);
  }
  return Outcome();
}

// ---------------------------------------------------------------------------
// After a failed solve: is (A, B) stabilisable? PBH test on the eigenvalues
// of A on or right of the imaginary axis: [A - lambda I, B] must have rank n.
template <class Ws>
Outcome Diagnose(Ws& ws, Outcome failure) {
  if (failure.status != CareStatus::kNoStabilizingSolution &&
      failure.status != CareStatus::kNumericalFailure) {
    return failure;
  }
  const int n = ws.n;
  if (!GeneralEigenvalues(ws, ws.A)) return failure;
  const double a_norm = ws.A.norm();
  const double ab_norm = std::sqrt(a_norm * a_norm + ws.B.squaredNorm());
  for (int k = 0; k < n; ++k) {
    const std::complex<double> lambda(ws.wr(k), ws.wi(k));
    // Stable unless within rounding of the axis: relative to the mode itself
    // (a fast oscillation with a slow decay is stable) plus the absolute
    // error of a computed eigenvalue.
    const double re_tol = 1e-8 * std::abs(lambda) + 100.0 * n * kEps * a_norm;
    if (lambda.real() < -re_tol || lambda.imag() < 0) continue;  // one of each conjugate pair
    const double sigma_min = PbhSmallestSingularValue(ws, lambda);
    if (sigma_min <= 1e-8 * ab_norm) {
      return Fail(CareStatus::kNotStabilizable,
                  "(A, B) is not stabilisable: the mode lambda = %.6g%+.6gi is uncontrollable "
                  "(smallest singular value of [A - lambda I, B] %.3g)",
                  lambda.real(), lambda.imag(), sigma_min);
    }
  }
  return failure;
}



// ---------------------------------------------------------------------------
// The cold stages (input checks, the Schur path, the eigenvalue check, the
// diagnosis) are compiled once per workspace in units of their own,
// care_stages_{fixed,dynamic}.cc, which build in parallel with the rest.
// The hot Newton path stays inline in care_fixed.cc.
using FixedWorkspace62 = Workspace<6, 2>;  // the controller's (care_fixed.cc)
using DynamicWorkspace = Workspace<kDyn, kDyn>;  // the dynamic API's (care.cc)
// The stages of workspace WS, declared (PREFIX extern) or instantiated
// (PREFIX empty, in its stage unit).
#define TRMS_CARE_COLD_STAGES(PREFIX, WS)                             \
  PREFIX template Outcome Validate(WS&, const CareOptions&);         \
  PREFIX template Outcome SchurSolve(WS&, const CareOptions&);       \
  PREFIX template Outcome CheckClosedLoopEigenvalues(WS&);           \
  PREFIX template Outcome Diagnose(WS&, Outcome)
TRMS_CARE_COLD_STAGES(extern, FixedWorkspace62);
TRMS_CARE_COLD_STAGES(extern, DynamicWorkspace);

// ---------------------------------------------------------------------------
// The one solve sequence of care.h, shared by the four entry points:
// check the input; with a warm start X0, Newton-Kleinman then the
// stabilising check; otherwise (or when that fails) the Schur method, Newton
// refinement and the check; on failure the PBH diagnosis.
struct SolveTrace {
  bool used_warm_start = false;  // the Newton-Kleinman path produced X
  bool fell_back = false;        // it was tried and the robust path was used
  int newton_iterations = 0;     // Lyapunov solves on the warm path
};

template <class Ws, class MatX0>
Outcome SolveSequence(Ws& ws, const CareOptions& options, const MatX0* X0, bool want_eigenvalues,
                      SolveTrace* trace) {
  ws.residual = kNaN;
  Outcome o = Validate(ws, options);
  if (!o.ok()) return o;
  if (X0 != nullptr) {
    if (X0->allFinite()) {
      o = NewtonKleinman(ws, *X0, options, &trace->newton_iterations);
      if (o.ok()) o = Finish(ws, options, true, want_eigenvalues);
      if (o.ok()) {
        trace->used_warm_start = true;
        return o;
      }
    }
    trace->fell_back = true;
    ws.residual = kNaN;
  }
  o = SchurSolve(ws, options);
  if (o.ok()) {
    Refine(ws, options);
    o = Finish(ws, options, true, want_eigenvalues);
  }
  if (!o.ok()) o = Diagnose(ws, o);
  return o;
}

template <int N, int M>
void Workspace<N, M>::Resize(int rows, int inputs) {
  n = rows;
  m = inputs;
  residual = kNaN;
  if constexpr (N == kDyn) {
    const int n2 = 2 * n, p = 2 * n + m;
    for (MatN* a : {&A, &Q, &q_checked, &X, &X_prev, &Ac, &W, &T1, &T2, &T3, &U1t, &U2t, &Usym,
                    &T, &U}) {
      a->setZero(n, n);
    }
    B.setZero(n, m);
    XB.setZero(n, m);
    R.setZero(m, m);
    K.setZero(m, n);
    for (MatP* a : {&H, &J, &Mb, &Qf}) a->setZero(p, p);
    scale.setOnes(p);
    tau.setZero(m);
    Hd.setZero(n2, n2);
    Jd.setZero(n2, n2);
    Z.setZero(n2, n2);
    alphar.setZero(n2);
    alphai.setZero(n2);
    beta.setZero(n2);
    bwork.setZero(n2);
    wr.setZero(n);
    wi.setZero(n);
    closed_loop.setZero(n);
    // Workspace queries (LWORK = -1) for the blocked LAPACK codes.
    int query = -1, info = 0, sdim = 0, one = 1;
    double opt = 0, dummy = 0;
    // DGGES, DORGQR, DGEES and DSYEV (3n), DGESVD of the 2n x 2(n + m) PBH form.
    int want = std::max({8 * n2, 6 * n2 + 16, p, 3 * n, 10 * n, 8 * n + 2 * m});
    dgges_("N", "V", "S", &SelectLeftHalfPlane, &n2, Hd.data(), &n2, Jd.data(), &n2, &sdim,
           alphar.data(), alphai.data(), beta.data(), &dummy, &one, Z.data(), &n2, &opt, &query,
           bwork.data(), &info, 1, 1, 1);
    if (info == 0) want = std::max(want, static_cast<int>(opt));
    dgees_("V", "N", nullptr, &n, T.data(), &n, &sdim, wr.data(), wi.data(), U.data(), &n, &opt,
           &query, bwork.data(), &info, 1, 1);
    if (info == 0) want = std::max(want, static_cast<int>(opt));
    dorgqr_(&p, &p, &m, Qf.data(), &p, tau.data(), &opt, &query, &info);
    if (info == 0) want = std::max(want, static_cast<int>(opt));
    lwork = want;
    work.setZero(lwork);
  }
}

template <int N, int M>
void Workspace<N, M>::QueryLapackWorkspace() {
  static_assert(N != kDyn, "dynamic sizes query in Resize");
  const int n2 = 2 * n;
  int query = -1, info = 0, sdim = 0, one = 1;
  double opt = 0, dummy = 0;
  dgges_("N", "V", "S", &SelectLeftHalfPlane, &n2, Hd.data(), &n2, Jd.data(), &n2, &sdim,
         alphar.data(), alphai.data(), beta.data(), &dummy, &one, Z.data(), &n2, &opt, &query,
         bwork.data(), &info, 1, 1, 1);
  const int minimum = std::max({8 * n2, 6 * n2 + 16, 2 * n + m, 3 * n, 10 * n, 8 * n + 2 * m});
  lwork = minimum;
  if (info == 0) lwork = std::max(minimum, std::min(kWork, static_cast<int>(opt)));
}


template <class Result, class Ws>
void Report(const Outcome& o, const Ws& ws, const SolveTrace& trace, Result* r) {
  static_assert(sizeof(r->message) == sizeof(o.text), "message buffers differ");
  r->status = o.status;
  std::memcpy(r->message, o.text, sizeof(o.text));
  r->residual = ws.residual;
  r->used_warm_start = trace.used_warm_start;
  r->fell_back = trace.fell_back;
  r->newton_iterations = trace.newton_iterations;
  if (o.ok()) {
    r->X = ws.X;
    r->K = ws.K;
  } else {
    r->X.setZero();
    r->K.setZero();
  }
}

}  // namespace care_detail

// ===========================================================================
// Fixed-size solver (instantiated in care_fixed.cc, and for small sizes in
// the tests).

template <int N, int M>
FixedCareSolver<N, M>::FixedCareSolver(const CareOptions& options) : options_(options) {
  std::string why;
  TRMS_DEMAND_MSG(options_.IsValid(&why), "CareOptions: " + why);
  ws_.QueryLapackWorkspace();
}

template <int N, int M>
const typename FixedCareSolver<N, M>::Result& FixedCareSolver<N, M>::Solve(const MatN& A,
                                                                           const MatNM& B,
                                                                           const MatN& Q,
                                                                           const MatM& R) {
  return Run(A, B, Q, R, static_cast<const MatN*>(nullptr));
}

template <int N, int M>
const typename FixedCareSolver<N, M>::Result& FixedCareSolver<N, M>::SolveWarm(
    const MatN& A, const MatNM& B, const MatN& Q, const MatM& R, const MatN& X0) {
  return Run(A, B, Q, R, &X0);
}

template <int N, int M>
const typename FixedCareSolver<N, M>::Result& FixedCareSolver<N, M>::Run(const MatN& A,
                                                                         const MatNM& B,
                                                                         const MatN& Q,
                                                                         const MatM& R,
                                                                         const MatN* X0) {
  result_ = Result();
  ws_.A = A;
  ws_.B = B;
  ws_.Q = Q;
  ws_.R = R;
  care_detail::SolveTrace trace;
  const care_detail::Outcome o =
      care_detail::SolveSequence(ws_, options_, X0, /*want_eigenvalues=*/false, &trace);
  care_detail::Report(o, ws_, trace, &result_);
  return result_;
}

// The controller's solver is instantiated once, in care_fixed.cc. A unit that
// includes this header for the kernels (the tests, the benchmarks) links to
// that instantiation instead of compiling the solver again: in a unity unit
// with the CARE tests it did, and the unit took 100 s and 2.9 GB.
extern template class FixedCareSolver<6, 2>;

}  // namespace trms

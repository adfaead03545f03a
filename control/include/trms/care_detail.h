// Implementation detail of care.h: the workspace of the CARE solver, sized at
// compile time for FixedCareSolver<N, M> and at run time (Eigen::Dynamic) for
// SolveCare/SolveCareWarm. Every buffer the algorithm writes lives here, so a
// fixed-size workspace makes the solve heap-free. Not part of the API: the
// members are documented where care.cc uses them.
#pragma once

#include <complex>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace trms::care_detail {

constexpr int kDyn = Eigen::Dynamic;
constexpr int Scaled(int k, int n) { return n == kDyn ? kDyn : k * n; }
constexpr int Sum(int a, int b) { return (a == kDyn || b == kDyn) ? kDyn : a + b; }
constexpr int Max(int a, int b) { return a > b ? a : b; }
// Unknowns of a symmetric N x N matrix (the Kronecker Lyapunov solve of the
// fixed-size Newton path); dynamic sizes use Bartels-Stewart instead.
constexpr int Triangle(int n) { return n == kDyn ? kDyn : n * (n + 1) / 2; }
// LAPACK workspace capacity of the fixed-size solver. DGGES needs at least
// max(8 n2, 6 n2 + 16) (n2 = 2n), DORGQR p = 2n + m, DGEES 3n; DGGES runs
// faster, and ATLAS's DGEQRF inside it does not malloc, when it gets its
// queried optimum n2 (1 + NB) + ..., NB the DGEQRF block size (10 with ATLAS,
// 32 in reference LAPACK): room for NB <= 64 is reserved.
constexpr int LapackWork(int n, int m) {
  return n == kDyn || m == kDyn
             ? kDyn
             : Max(Max(8 * 2 * n, 65 * 2 * n + 16), Max(2 * n + m, 3 * n));
}

template <int N, int M>
struct Workspace {
  static_assert(N == kDyn || (N >= 1 && N <= 12),
                "FixedCareSolver: the Kronecker Lyapunov solve is sized for N <= 12");
  static_assert(M == kDyn || M >= 1, "FixedCareSolver: M >= 1");
  static_assert((N == kDyn) == (M == kDyn), "either both sizes are fixed or both dynamic");
  static constexpr int kN = N;
  static constexpr int kN2 = Scaled(2, N);  // Hamiltonian size 2n
  static constexpr int kP = Sum(kN2, M);    // extended pencil size 2n + m
  static constexpr int kS = Triangle(N);    // symmetric unknowns n(n+1)/2
  static constexpr int kWork = LapackWork(N, M);

  using MatN = Eigen::Matrix<double, N, N>;
  using MatNM = Eigen::Matrix<double, N, M>;
  using MatM = Eigen::Matrix<double, M, M>;
  using MatMN = Eigen::Matrix<double, M, N>;
  using MatN2 = Eigen::Matrix<double, kN2, kN2>;
  using MatP = Eigen::Matrix<double, kP, kP>;
  using MatS = Eigen::Matrix<double, kS, kS>;
  using VecN = Eigen::Matrix<double, N, 1>;
  using VecN2 = Eigen::Matrix<double, kN2, 1>;
  using VecP = Eigen::Matrix<double, kP, 1>;
  using VecM = Eigen::Matrix<double, M, 1>;
  using VecS = Eigen::Matrix<double, kS, 1>;
  using VecW = Eigen::Matrix<double, kWork, 1>;
  using VecIN2 = Eigen::Matrix<int, kN2, 1>;
  using VecCN = Eigen::Matrix<std::complex<double>, N, 1>;

  int n = N == kDyn ? 0 : N;
  int m = M == kDyn ? 0 : M;

  // Problem data: A, B as given, Q and R symmetrised.
  MatN A, Q;
  MatNM B;
  MatM R;
  Eigen::LLT<MatM> r_llt;
  MatN q_checked;  // the last Q that passed the PSD check (fixed solver cache)
  bool q_checked_valid = false;

  // Candidate solution and its by-products.
  MatN X, X_prev, Ac, W, T1, T2, T3;
  double residual = 0;  // relative residual of X (care.h), NaN before one is computed
  MatNM XB;
  MatMN K;
  Eigen::LLT<MatN> x_llt, w_llt;
  VecCN closed_loop;  // eig(Ac) when the certificate does not apply

  // Schur path: extended pencil H - s J, its balancing and QR deflation,
  // the ordered QZ, and the stable-subspace basis.
  MatP H, J, Mb, Qf;
  VecP scale;
  VecM tau;
  MatN2 Hd, Jd, Z;
  VecN2 alphar, alphai, beta;
  VecIN2 bwork;
  VecW work;
  int lwork = kWork == kDyn ? 0 : kWork;
  Eigen::PartialPivLU<MatN> u1_lu;
  MatN U1t, U2t, Usym;

  // Newton path, fixed N: Bartels-Stewart on the real Schur form of Ac
  // (Eigen's, fixed-size members); the elimination solve of the Lyapunov
  // operator on symmetric matrices (SolveLyapunovElimination) uses L, rhs.
  Eigen::RealSchur<MatN> schur;
  MatS L;    // overwritten by its LU factors
  VecS rhs;  // overwritten by the solution
  // Newton path, dynamic n: Bartels-Stewart (real Schur of Ac, DTRSYL). The
  // cold stages' LAPACK spectra (care_impl.h) also work in T, wr, wi (and,
  // for the PBH test of the diagnosis, in H and alphar).
  MatN T, U;
  VecN wr, wi;

  // Sizes the dynamic buffers and the LAPACK workspace (queried).
  void Resize(int rows, int inputs);
  // Fixed sizes: sets lwork to DGGES's queried optimum, capped by the
  // capacity kWork (never below the documented minimum).
  void QueryLapackWorkspace();
};

}  // namespace trms::care_detail

// Continuous-time algebraic Riccati equation (CARE)
//
//   A'X + XA - X B R^-1 B' X + Q = 0,     K = R^-1 B' X,
//
// (docs/model.md step 5 writes it as L B R^-1 B' L - A'L - LA = Q, the same
// equation), solved for the stabilising X (eig(A - B K) in the open left half
// plane). A: n x n, B: n x m, Q: n x n symmetric positive semidefinite,
// R: m x m symmetric positive definite, n, m >= 1; any consistent units (X has
// the units of Q times time). Pure functions returning a result struct;
// outcomes are statuses, never exceptions.
//
// Robust path (SolveCare, FixedCareSolver::Solve): the Schur method of Laub
// (1979) in the generalized-eigenvalue form of Van Dooren (1981), exactly as
// SciPy's solve_continuous_are does it:
//   1. the extended Hamiltonian pencil of size 2n + m,
//        [ A   0   B ]       [ I 0 0 ]
//        [-Q  -A'  0 ] - s * [ 0 I 0 ]  ,
//        [ 0   B'  R ]       [ 0 0 0 ]
//      which never forms R^-1 (R may be ill-conditioned);
//   2. balancing (options.balance): LAPACK DGEBAL (scaling only) on
//      |H| + |J| with the diagonal removed, then the scaling forced to the
//      symplectic form diag(D, D^-1, D_R), D = 2^round((log2 s_{n+i} - log2 s_i)/2)
//      (Benner 2001, "Symplectic balancing of Hamiltonian matrices"): powers of
//      two, so the scaling itself adds no rounding;
//   3. deflation of the R columns by a QR factorisation (Van Dooren eq. 55),
//      leaving a 2n x 2n pencil;
//   4. ordered QZ (LAPACK DGGES) with the n left-half-plane eigenvalues first;
//      their deflating subspace is span [U1; U2];
//   5. X = U2 U1^-1 (LU of U1, reciprocal condition >= machine epsilon), undo
//      the balancing, reject when U1'U2 is far from symmetric (eigenvalues on or
//      too near the imaginary axis; Laub, Thm. 5), and return (X + X')/2.
//   6. Newton refinement (Kenney, Laub, Wette 1989): up to
//      options.max_refinement_steps Newton-Kleinman steps from that X, each kept
//      only if it lowers the residual (below 16 eps nothing is done). The Schur
//      X is stabilising, so the step is well defined; on ill-conditioned
//      problems (one input driving many states, cheap control) it gains orders
//      of magnitude in the residual.
// Then K, the closed-loop eigenvalues and the residual below are computed and
// checked.
//
// Fast path (SolveCareWarm, FixedCareSolver::SolveWarm): Newton-Kleinman
// (Kleinman 1968) from X0, the previous sample's solution:
//   K_k = R^-1 B' X_k,  (A - B K_k)' X_{k+1} + X_{k+1} (A - B K_k) = -(Q + K_k' R K_k),
// which converges quadratically when A - B K_0 is stable and X0 is close, so
// 1-3 steps suffice when the matrices change little. It stops when the relative
// change ||X_{k+1} - X_k||_F / ||X_{k+1}||_F or the relative residual is at or
// below options.newton_tolerance (so its X agrees with the robust path's to
// about the conditioning of the problem times that tolerance, not to the last
// digit). It falls back to the robust path (fell_back = true) when X0 is not
// finite, when a Lyapunov solve fails, when the iteration does not converge
// within options.max_newton_iterations, or when the result is not
// stabilising. Lyapunov solves: Bartels-Stewart (LAPACK DGEES + DTRSYL) for
// dynamic sizes, a linear system in the n(n+1)/2 unknowns of X for fixed ones
// (for n = 6 twice as fast as Bartels-Stewart on Eigen's fixed-size real
// Schur form, which care_impl.h also has: BM_LyapunovSolve6* in
// tests/bench/bench_lyapunov.cc).
//
// Relative residual (a backward-error measure, the one reported everywhere):
//   residual = ||A'X + XA - XBR^-1B'X + Q||_F / (||Q||_F + 2||A'X||_F + ||XBR^-1B'X||_F)
// (0 when the denominator is 0). A result above options.max_relative_residual is
// kNumericalFailure.
//
// Checks, in this order: dimensions, finiteness, R symmetric (relative
// tolerance options.symmetry_tolerance) and positive definite (Cholesky),
// Q symmetric and positive semidefinite (smallest eigenvalue >=
// -options.q_psd_tolerance ||Q||_2). A candidate X is stabilising when every
// eigenvalue of A - BK has Re < -10 eps ||A - BK||_F (a margin above the
// rounding of the eigenvalues, so that modes left on the imaginary axis are
// not taken as stable); the fixed-size solver first tries the Lyapunov
// certificate X > 0, -(Ac'X + X Ac) > 0 (Cholesky, with a margin above the
// rounding of that product), which proves it without eigenvalues. When the
// solve fails, a PBH test (rank [A - lambda I, B] < n for an eigenvalue lambda
// of A with Re(lambda) >= -(1e-8 |lambda| + 100 n eps ||A||_F): smallest
// singular value <= 1e-8 ||[A B]||_F) tells kNotStabilizable from the status
// of the failure. Those eigenvalues and singular values are LAPACK's (DSYEV,
// DGEES, DGESVD), the Schur method's QZ too (DGGES).
// That test is not scale invariant: on a badly scaled system that the Schur
// method also fails on (e.g. with balance = false) it may call a controllable
// mode uncontrollable.
#pragma once

#include <string>

#include <Eigen/Core>

#include "trms/care_detail.h"

namespace trms {

enum class CareStatus {
  kSuccess,
  kNonFiniteInput,      // a NaN or Inf in A, B, Q or R
  kBadDimensions,       // A not n x n, B not n x m, Q not n x n, R not m x m (or X0 not n x n)
  kRNotPositiveDefinite,
  kQNotSymmetricPsd,
  kNotStabilizable,     // (A, B) has an uncontrollable mode with Re >= 0
  kNoStabilizingSolution,  // Hamiltonian eigenvalues on (or too near) the imaginary axis
  kNumericalFailure,    // the solve failed, or the residual is not small
};
const char* CareStatusName(CareStatus s);  // "success", "non_finite_input", ...

struct CareOptions {
  bool balance = true;               // scale the Hamiltonian before the Schur step
  double symmetry_tolerance = 1e-10; // relative, for Q and R: ||Q - Q'||_max <= tol ||Q||_max
  // Q is accepted as PSD when lambda_min(Q) >= -q_psd_tolerance max|lambda(Q)|.
  // +infinity disables the check (SciPy checks symmetry only; CAREX example 3
  // has a Q whose rounded data make it indefinite by 8e-5 relative).
  double q_psd_tolerance = 1e-11;
  int max_newton_iterations = 8;     // warm path
  double newton_tolerance = 1e-12;   // relative change of X (or relative residual) that ends the warm path
  double max_relative_residual = 1e-6;  // above it the result is kNumericalFailure
  int max_refinement_steps = 4;      // Newton steps after the Schur solution (0: none)
  bool IsValid(std::string* why) const;
};

struct CareResult {
  Eigen::MatrixXd X;                 // stabilising solution (n x n, symmetric); empty unless kSuccess
  Eigen::MatrixXd K;                 // gain R^-1 B' X (m x n); empty unless kSuccess
  Eigen::VectorXcd closed_loop_eigenvalues;  // eig(A - B K); empty unless kSuccess
  double residual = 0;               // ||A'X + XA - XBR^-1B'X + Q||_F / (||Q||_F + 2||A'X||_F + ||XBR^-1B'X||_F)
                                     // of the candidate X; NaN when no candidate was computed
  CareStatus status = CareStatus::kNumericalFailure;
  std::string message;               // human-readable detail for non-success
  bool used_warm_start = false;      // the Newton-Kleinman path produced X
  bool fell_back = false;            // warm path was tried and the robust path was used
  int newton_iterations = 0;         // Lyapunov solves done on the warm path
};

// Robust path: Schur method on the (balanced) Hamiltonian, any n, m.
// Allocates (dynamic sizes); see FixedCareSolver for the control loop.
CareResult SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const CareOptions& options = CareOptions());

// Fast path: Newton-Kleinman warm-started from X0 (the previous sample's X);
// falls back to SolveCare when X0 is not stabilising or Newton does not
// converge (result.fell_back = true). Lyapunov solves by Bartels-Stewart
// (LAPACK DGEES + DTRSYL).
CareResult SolveCareWarm(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                         const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                         const Eigen::MatrixXd& X0, const CareOptions& options = CareOptions());

// Allocation-free variant for fixed sizes (the controller's N = 6, M = 2):
// every buffer is a member, sized at compile time, so Solve/SolveWarm never
// touch the heap (the LAPACK routines of the robust path work in the member
// workspace; tests/control/care_warm_test.cc counts malloc calls to prove it).
// Same mathematics and statuses as the functions above, except that the
// Newton step's Lyapunov equation is solved as a linear system in the
// n(n+1)/2 unknowns of the symmetric X (see care.cc), hence N <= 12; in
// n(n+1)/2 - 3 when the closed loop A - B K has the second-order structure
// [0 I 0; G H] (the TRMS's always: control/src/care_impl.h).
// Explicitly instantiated for <6,2> in control/src/care_fixed.cc (the tests
// instantiate <1,1> and <2,1> from the private control/src/care_impl.h); other
// sizes need such a line. Not thread-safe per object (one solver per thread).
// Heap: none in Solve/SolveWarm, on every path including failures, with
// Debian's ATLAS LAPACK (the default here) and with reference LAPACK, for
// 2N <= 12. ATLAS's DGEQRF, called inside DGGES, mallocs when its workspace is
// below the queried optimum, so the constructor queries it (the capacity is
// care_detail::LapackWork); for pencils 2N >= 24 ATLAS's BLAS mallocs inside
// DGGES whatever the workspace, so larger instantiations would allocate on the
// robust path (the Newton path never calls LAPACK).
template <int N, int M>
class FixedCareSolver {
 public:
  using MatN = Eigen::Matrix<double, N, N>;
  using MatNM = Eigen::Matrix<double, N, M>;
  using MatM = Eigen::Matrix<double, M, M>;
  using MatMN = Eigen::Matrix<double, M, N>;
  struct Result {
    MatN X = MatN::Zero();           // zero unless kSuccess
    MatMN K = MatMN::Zero();         // zero unless kSuccess
    double residual = 0;             // as CareResult::residual
    CareStatus status = CareStatus::kNumericalFailure;
    bool used_warm_start = false;
    bool fell_back = false;
    int newton_iterations = 0;
    char message[160] = {};          // human-readable detail for non-success ("" on success)
  };
  explicit FixedCareSolver(const CareOptions& options = CareOptions());
  // Robust (Schur) path.
  const Result& Solve(const MatN& A, const MatNM& B, const MatN& Q, const MatM& R);
  // Newton-Kleinman from X0, falling back to Solve.
  const Result& SolveWarm(const MatN& A, const MatNM& B, const MatN& Q, const MatM& R,
                          const MatN& X0);
  const Result& result() const { return result_; }
  const CareOptions& options() const { return options_; }

 private:
  // The one solve sequence (care_impl.h) from X0 (nullptr: robust path only).
  const Result& Run(const MatN& A, const MatNM& B, const MatN& Q, const MatM& R, const MatN* X0);

  CareOptions options_;
  Result result_;
  care_detail::Workspace<N, M> ws_;  // every buffer of the solve (care_detail.h)
};

}  // namespace trms

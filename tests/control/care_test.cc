// The CARE solver (trms/care.h): analytic cases, random and badly scaled
// systems, the warm (Newton-Kleinman) path against the robust (Schur) path,
// every failure status, the fixed-size solver's heap use, and the CAREX
// benchmark collection against SciPy's accuracy requirements.
#include "trms/care.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "heap_counter.h"
#include "trms/model.h"

namespace trms {
namespace {

using Eigen::MatrixXd;

// The residual the Schur path's Newton refinement aims at (care.h, step 6):
// a well-conditioned problem ends at or below it.
constexpr double kTargetResidual = 16 * std::numeric_limits<double>::epsilon();

// max |XA + A'X + Q - XB R^-1 B'X|, the quantity SciPy's test_solvers.py
// compares with zero (assert_array_almost_equal(res, 0, decimal)).
double MaxAbsResidual(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                      const MatrixXd& X) {
  const MatrixXd out = X * B;
  const MatrixXd res = X * A + A.transpose() * X + Q - out * R.lu().solve(out.transpose());
  return res.cwiseAbs().maxCoeff();
}

MatrixXd RandomMatrix(std::mt19937_64& rng, int rows, int cols) {
  std::normal_distribution<double> normal(0.0, 1.0);
  MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) m(i, j) = normal(rng);
  }
  return m;
}

void ExpectStabilising(const CareResult& r, const MatrixXd& A, const MatrixXd& B) {
  ASSERT_EQ(r.status, CareStatus::kSuccess) << r.message;
  const MatrixXd Ac = A - B * r.K;
  const Eigen::VectorXcd ev = Ac.eigenvalues();
  EXPECT_LT(ev.real().maxCoeff(), 0.0);
  EXPECT_EQ(r.closed_loop_eigenvalues.size(), A.rows());
  EXPECT_LT(r.closed_loop_eigenvalues.real().maxCoeff(), 0.0);
  EXPECT_EQ((r.X - r.X.transpose()).norm(), 0.0);  // returned exactly symmetric
}

// ---------------------------------------------------------------------------
// Analytic solutions.

// Scalar CARE 2 a x - b^2 x^2 / r + q = 0, stabilising root
// x = r (a + sqrt(a^2 + b^2 q / r)) / b^2 (closed loop -sqrt(a^2 + b^2 q / r)).
double ScalarSolution(double a, double b, double q, double r) {
  return r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
}

TEST(Care, ScalarMatchesClosedForm) {
  const double cases[][4] = {{1, 1, 1, 1},     {-1, 1, 1, 1},   {3, 0.5, 2, 0.1},
                             {-2, 4, 0.3, 7},  {1e-3, 1, 1, 1}, {5, 1, 0, 1},
                             {0, 1, 1, 1},     {-3, 2, 1e6, 1e-4}};
  for (const auto& c : cases) {
    const MatrixXd A = MatrixXd::Constant(1, 1, c[0]), B = MatrixXd::Constant(1, 1, c[1]);
    const MatrixXd Q = MatrixXd::Constant(1, 1, c[2]), R = MatrixXd::Constant(1, 1, c[3]);
    const double x = ScalarSolution(c[0], c[1], c[2], c[3]);
    const CareResult r = SolveCare(A, B, Q, R);
    ASSERT_NO_FATAL_FAILURE(ExpectStabilising(r, A, B));
    EXPECT_NEAR(r.X(0, 0), x, 1e-13 * std::abs(x)) << "a=" << c[0] << " b=" << c[1];
    EXPECT_NEAR(r.K(0, 0), c[1] * x / c[3], 1e-13 * std::abs(c[1] * x / c[3]));
    EXPECT_NEAR(r.closed_loop_eigenvalues(0).real(),
                -std::sqrt(c[0] * c[0] + c[1] * c[1] * c[2] / c[3]),
                1e-12 * std::sqrt(c[0] * c[0] + c[1] * c[1] * c[2] / c[3]));
    EXPECT_LE(r.residual, kTargetResidual);

    FixedCareSolver<1, 1> fixed;
    const auto& f = fixed.Solve(A, B, Q, R);
    ASSERT_EQ(f.status, CareStatus::kSuccess) << f.message;
    EXPECT_NEAR(f.X(0, 0), x, 1e-13 * std::abs(x));
  }
}

TEST(Care, StableScalarWithoutStateWeightHasZeroSolution) {
  // a < 0, q = 0: the roots are x = 0 (closed loop a, stable) and x = 2 a r / b^2
  // (closed loop -a, unstable); the stabilising one is 0.
  const MatrixXd A = MatrixXd::Constant(1, 1, -2.0), B = MatrixXd::Constant(1, 1, 1.0);
  const MatrixXd Q = MatrixXd::Zero(1, 1), R = MatrixXd::Constant(1, 1, 1.0);
  const CareResult r = SolveCare(A, B, Q, R);
  ASSERT_NO_FATAL_FAILURE(ExpectStabilising(r, A, B));
  EXPECT_NEAR(r.X(0, 0), 0.0, 1e-15);
  FixedCareSolver<1, 1> fixed;  // X = 0 defeats the Cholesky certificate: eigenvalue check
  const auto& f = fixed.Solve(A, B, Q, R);
  ASSERT_EQ(f.status, CareStatus::kSuccess) << f.message;
  EXPECT_NEAR(f.X(0, 0), 0.0, 1e-15);
}

TEST(Care, DoubleIntegratorMatchesClosedForm) {
  // A = [0 1; 0 0], B = [0; 1], Q = diag(q1, q2), R = r:
  //   x12 = sqrt(q1 r), x22 = sqrt(r (q2 + 2 x12)), x11 = x12 x22 / r.
  for (const auto& w : {Eigen::Vector3d(1, 2, 1), Eigen::Vector3d(100, 0, 0.01),
                        Eigen::Vector3d(1e-4, 1e3, 10)}) {
    const double q1 = w(0), q2 = w(1), rr = w(2);
    MatrixXd A(2, 2), B(2, 1), Q = MatrixXd::Zero(2, 2), R(1, 1);
    A << 0, 1, 0, 0;
    B << 0, 1;
    Q.diagonal() << q1, q2;
    R << rr;
    const double x12 = std::sqrt(q1 * rr), x22 = std::sqrt(rr * (q2 + 2 * x12));
    MatrixXd X(2, 2);
    X << x12 * x22 / rr, x12, x12, x22;
    const CareResult r = SolveCare(A, B, Q, R);
    ASSERT_NO_FATAL_FAILURE(ExpectStabilising(r, A, B));
    EXPECT_LE((r.X - X).norm(), 1e-13 * X.norm()) << r.X;
    EXPECT_LE((r.K - R.inverse() * B.transpose() * X).norm(), 1e-12 * r.K.norm());
    EXPECT_LE(r.residual, kTargetResidual);

    FixedCareSolver<2, 1> fixed;
    const auto& f = fixed.Solve(A, B, Q, R);
    ASSERT_EQ(f.status, CareStatus::kSuccess) << f.message;
    EXPECT_LE((f.X - X).norm(), 1e-13 * X.norm());
    const auto& g = fixed.SolveWarm(A, B, Q, R, 1.01 * X);
    ASSERT_EQ(g.status, CareStatus::kSuccess) << g.message;
    EXPECT_TRUE(g.used_warm_start);
    EXPECT_LE((g.X - X).norm(), 1e-13 * X.norm());
  }
}

// ---------------------------------------------------------------------------
// Random and badly scaled systems.

struct Problem {
  MatrixXd A, B, Q, R;
};

// Random A (typically with unstable modes), B, a PSD Q of rank about n/2 and
// an SPD R: stabilisable and detectable with probability one.
Problem RandomProblem(std::mt19937_64& rng, int n, int m) {
  Problem p;
  p.A = RandomMatrix(rng, n, n);
  p.B = RandomMatrix(rng, n, m);
  const MatrixXd G = RandomMatrix(rng, n, n / 2 + 1);
  p.Q = G * G.transpose();
  const MatrixXd H = RandomMatrix(rng, m, m);
  p.R = H * H.transpose() + MatrixXd::Identity(m, m);
  return p;
}

double ControllabilityCondition(const MatrixXd& A, const MatrixXd& B) {
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  MatrixXd C(n, n * m), P = B;
  for (int k = 0; k < n; ++k, P = A * P) C.middleCols(k * m, m) = P;
  const Eigen::VectorXd sv = Eigen::JacobiSVD<MatrixXd>(C).singularValues();
  return sv(0) / sv(n - 1);
}

TEST(Care, RandomStabilizableSystemsHaveTinyResidual) {
  // Systems with n > 13 m are left out: there a random A makes
  // [B, AB, ..., A^(n-1) B] so ill-conditioned (1e14 to 1e16 at n = 21,
  // m = 1; 1e19 to 1e21 at n = 34, m = 2) that the system is numerically
  // uncontrollable in double precision and ||X|| reaches 1e9 to 1e14; see
  // IllConditionedRandomSystems for those.
  std::mt19937_64 rng(20240601);
  for (int n : {2, 3, 5, 8, 13, 21, 34}) {
    for (int m : {1, 2, 4}) {
      for (int trial = 0; trial < 3; ++trial) {
        const Problem p = RandomProblem(rng, n, m);
        if (n > 13 * m) continue;
        const CareResult r = SolveCare(p.A, p.B, p.Q, p.R);
        ASSERT_NO_FATAL_FAILURE(ExpectStabilising(r, p.A, p.B)) << "n=" << n << " m=" << m;
        EXPECT_LE(r.residual, 1e-12) << "n=" << n << " m=" << m << " trial " << trial;
        // X is PSD (Q PSD, stabilising solution).
        EXPECT_GE(Eigen::SelfAdjointEigenSolver<MatrixXd>(r.X).eigenvalues()(0),
                  -1e-12 * r.X.norm());
      }
    }
  }
}

TEST(Care, IllConditionedRandomSystems) {
  // The random systems with n > 13 m that the test above skips (same seed):
  // controllability conditions of 1e14 to 1e29. Nothing can
  // promise 1e-12 here; what must hold is that every answer is either an
  // honest failure status or a stabilising X with a residual under the bound,
  // and that the Newton refinement gains at least two orders of magnitude
  // over the bare Schur solution whenever both succeed.
  std::mt19937_64 rng(20240601);
  CareOptions bare;
  bare.max_refinement_steps = 0;
  bare.max_relative_residual = 1.0;  // see the unrefined residual, whatever it is
  int refined_better = 0, both = 0;
  for (int n : {2, 3, 5, 8, 13, 21, 34}) {
    for (int m : {1, 2, 4}) {
      for (int trial = 0; trial < 3; ++trial) {
        const Problem p = RandomProblem(rng, n, m);
        if (n <= 13 * m) continue;
        const CareResult r = SolveCare(p.A, p.B, p.Q, p.R);
        const CareResult u = SolveCare(p.A, p.B, p.Q, p.R, bare);
        std::printf("  n=%d m=%d trial %d: cond(ctrb) %.1e, refined %s %.2e, bare %s %.2e\n", n,
                    m, trial, ControllabilityCondition(p.A, p.B), CareStatusName(r.status),
                    r.residual, CareStatusName(u.status), u.residual);
        if (r.status == CareStatus::kSuccess) {
          ASSERT_NO_FATAL_FAILURE(ExpectStabilising(r, p.A, p.B));
          EXPECT_LE(r.residual, CareOptions().max_relative_residual);
        } else {
          EXPECT_FALSE(r.message.empty());
        }
        if (r.status == CareStatus::kSuccess && u.status == CareStatus::kSuccess) {
          ++both;
          refined_better += r.residual <= 1e-2 * u.residual;
        }
      }
    }
  }
  EXPECT_GT(both, 0);
  EXPECT_EQ(refined_better, both);
}

TEST(Care, FixedSolverAgreesWithDynamicOnRandomSystems) {
  std::mt19937_64 rng(7);
  FixedCareSolver<6, 2> fixed;
  for (int trial = 0; trial < 20; ++trial) {
    const Problem p = RandomProblem(rng, 6, 2);
    const CareResult r = SolveCare(p.A, p.B, p.Q, p.R);
    ASSERT_EQ(r.status, CareStatus::kSuccess) << r.message;
    const auto& f = fixed.Solve(p.A, p.B, p.Q, p.R);
    ASSERT_EQ(f.status, CareStatus::kSuccess) << f.message;
    // Same Schur step; the refinement's Lyapunov solves differ (Kronecker
    // against Bartels-Stewart).
    EXPECT_LE((f.X - r.X).norm(), 1e-12 * r.X.norm());
    EXPECT_LE((f.K - r.K).norm(), 1e-12 * r.K.norm());
    EXPECT_LE(f.residual, 1e-12);
  }
}

TEST(Care, BadlyScaledSimilarityIsUndoneByBalancing) {
  // A_s = T A T^-1, B_s = T B, Q_s = T^-1 Q T^-1 with T = diag(10^k), k in
  // [-4, 4]: the solution is X_s = T^-1 X T^-1. Entries of the scaled data
  // span 16 orders of magnitude; the balanced Schur method recovers X.
  std::mt19937_64 rng(11);
  const int n = 6, m = 2;
  for (int trial = 0; trial < 5; ++trial) {
    Problem p = RandomProblem(rng, n, m);
    p.Q.diagonal().array() += 1.0;  // PD, so no scaled direction is unweighted
    const CareResult ref = SolveCare(p.A, p.B, p.Q, p.R);
    ASSERT_EQ(ref.status, CareStatus::kSuccess);
    Eigen::VectorXd t(n);
    for (int i = 0; i < n; ++i) t(i) = std::pow(10.0, -4.0 + 8.0 * i / (n - 1));
    const MatrixXd T = t.asDiagonal(), Ti = t.cwiseInverse().asDiagonal();
    const MatrixXd As = T * p.A * Ti, Bs = T * p.B, Qs = Ti * p.Q * Ti;
    const CareResult r = SolveCare(As, Bs, Qs, p.R);
    ASSERT_EQ(r.status, CareStatus::kSuccess) << r.message;
    const MatrixXd X_back = T * r.X * T;
    const double err = (X_back - ref.X).norm() / ref.X.norm();
    EXPECT_LE(err, 1e-10) << "trial " << trial;
    CareOptions no_balance;
    no_balance.balance = false;
    const CareResult u = SolveCare(As, Bs, Qs, p.R, no_balance);
    const double err_u = u.status == CareStatus::kSuccess
                             ? (T * u.X * T - ref.X).norm() / ref.X.norm()
                             : std::numeric_limits<double>::infinity();
    std::printf("  scaled trial %d: relative error of X with balancing %.2e, without %.2e (%s)\n",
                trial, err, err_u, CareStatusName(u.status));
  }
}

TEST(Care, ExtremeControlWeights) {
  // Cheap control (R -> 0) and expensive control (R -> infinity) on a random
  // system; the extended pencil never inverts R. Without the Newton
  // refinement the Schur residual is 1.4e-5 at rho = 1e-12 and 1.2e-3 at
  // rho = 1e12 (both rejected); with it, 5e-11 and 8e-16. At rho = 1e-12 the
  // closed loop spans six orders of magnitude (eigenvalues ~ -1/sqrt(rho)
  // next to the finite zeros) and the Lyapunov solves of the refinement stall
  // at 5e-11; the bound there is 1e-9, elsewhere 1e-12.
  std::mt19937_64 rng(3);
  const Problem p = RandomProblem(rng, 5, 2);
  for (double rho : {1e-12, 1e-6, 1e6, 1e12}) {
    const MatrixXd R = rho * p.R;
    const CareResult r = SolveCare(p.A, p.B, p.Q, R);
    ASSERT_NO_FATAL_FAILURE(ExpectStabilising(r, p.A, p.B)) << "rho = " << rho;
    std::printf("  rho = %.0e: relative residual %.2e\n", rho, r.residual);
    EXPECT_LE(r.residual, rho < 1e-9 ? 1e-9 : 1e-12) << "rho = " << rho;
    EXPECT_LE(MaxAbsResidual(p.A, p.B, p.Q, R, r.X), 1e-9 * (p.Q.norm() + r.X.norm()))
        << "rho = " << rho;
  }
}

// ---------------------------------------------------------------------------
// Warm path.

struct TrmsProblem {
  StateMatrix A, Q;
  InputMatrix B;
  Eigen::Matrix2d R;
};

TrmsProblem TrmsAt(const StateVector& x, const InputVector& u) {
  const Linearization lin = Linearize(NominalParameters(), x, u);
  EXPECT_TRUE(lin.ok);
  TrmsProblem t;
  t.A = lin.A;
  t.B = lin.B;
  t.Q = Eigen::Matrix<double, 6, 1>(200, 100, 10, 5, 1e-3, 1e-3).asDiagonal();
  t.R = Eigen::Vector2d(1e3, 2e3).asDiagonal();
  return t;
}

TEST(CareWarm, FollowsATrmsTrajectoryInOneToThreeSteps) {
  // Samples 10 ms apart along a trajectory near the equilibrium at
  // (0.1, 0.2) rad: pitch and yaw at 0.2 and 0.3 rad/s, accelerating by 2
  // and 3 rad/s^2, the main rotor speeding up by 100 rad/s^2. Each warm solve
  // starts from the previous sample's X.
  const Equilibrium eq = ComputeEquilibrium(NominalParameters(), 0.1, 0.2);
  ASSERT_TRUE(eq.converged);
  StateVector dx;
  dx << 0.002, 0.003, 0.02, 0.03, 1.0, 0.0;
  auto state = [&](int k) {
    StateVector x = eq.x + k * dx;
    x(kDAlphaV) += 0.2;
    x(kDAlphaH) += 0.3;
    return x;
  };
  FixedCareSolver<6, 2> fixed, robust;
  TrmsProblem t = TrmsAt(state(0), eq.u);
  Eigen::Matrix<double, 6, 6> X = fixed.Solve(t.A, t.B, t.Q, t.R).X;
  int max_steps = 0;
  for (int k = 1; k <= 30; ++k) {
    t = TrmsAt(state(k), eq.u);
    const auto& w = fixed.SolveWarm(t.A, t.B, t.Q, t.R, X);
    ASSERT_EQ(w.status, CareStatus::kSuccess) << w.message;
    EXPECT_TRUE(w.used_warm_start) << "sample " << k;
    EXPECT_FALSE(w.fell_back);
    EXPECT_GE(w.newton_iterations, 1);
    EXPECT_LE(w.newton_iterations, 3) << "sample " << k;
    max_steps = std::max(max_steps, w.newton_iterations);
    X = w.X;
    const auto& s = robust.Solve(t.A, t.B, t.Q, t.R);
    ASSERT_EQ(s.status, CareStatus::kSuccess);
    EXPECT_LE((X - s.X).norm(), 1e-10 * s.X.norm()) << "sample " << k;
    EXPECT_LE((fixed.result().K - s.K).norm(), 1e-10 * s.K.norm());
    EXPECT_LE(w.residual, 1e-12);
  }
  std::printf("  most Newton steps per sample: %d\n", max_steps);
}

TEST(CareWarm, DynamicWarmPathEqualsRobustPath) {
  // X0 = the solution for A perturbed by delta (relative, per entry about
  // delta ||A|| / n): delta = 1e-4 is a small change (<= 3 Newton steps),
  // 1e-3 a larger one (up to 5 steps measured at n = 25); both must end at
  // the robust path's X.
  for (double delta : {1e-4, 1e-3}) {
    std::mt19937_64 rng(5);
    for (int n : {3, 6, 12, 25}) {
      const Problem p = RandomProblem(rng, n, 2);
      const CareResult ref = SolveCare(p.A, p.B, p.Q, p.R);
      ASSERT_EQ(ref.status, CareStatus::kSuccess);
      const MatrixXd A_prev = p.A + delta * p.A.norm() / n * RandomMatrix(rng, n, n);
      const CareResult prev = SolveCare(A_prev, p.B, p.Q, p.R);
      ASSERT_EQ(prev.status, CareStatus::kSuccess);
      const CareResult w = SolveCareWarm(p.A, p.B, p.Q, p.R, prev.X);
      ASSERT_EQ(w.status, CareStatus::kSuccess) << w.message;
      EXPECT_TRUE(w.used_warm_start);
      EXPECT_FALSE(w.fell_back);
      if (delta <= 1e-4) {
        EXPECT_LE(w.newton_iterations, 3) << "n = " << n;
      }
      std::printf("  delta %.0e, n = %2d: %d Newton steps\n", delta, n, w.newton_iterations);
      EXPECT_LE((w.X - ref.X).norm(), 1e-10 * ref.X.norm()) << "n = " << n;
      EXPECT_LE(w.residual, 1e-12);
      ASSERT_NO_FATAL_FAILURE(ExpectStabilising(w, p.A, p.B));
    }
  }
}

TEST(CareWarm, FixedWarmEqualsDynamicWarm) {
  std::mt19937_64 rng(9);
  FixedCareSolver<6, 2> fixed;
  for (int trial = 0; trial < 10; ++trial) {
    const Problem p = RandomProblem(rng, 6, 2);
    const CareResult ref = SolveCare(p.A, p.B, p.Q, p.R);
    ASSERT_EQ(ref.status, CareStatus::kSuccess);
    const MatrixXd X0 = ref.X + 1e-4 * ref.X.norm() * RandomMatrix(rng, 6, 6);
    const CareResult d = SolveCareWarm(p.A, p.B, p.Q, p.R, X0);
    const auto& f = fixed.SolveWarm(p.A, p.B, p.Q, p.R, X0);
    ASSERT_EQ(d.status, CareStatus::kSuccess);
    ASSERT_EQ(f.status, CareStatus::kSuccess);
    EXPECT_TRUE(d.used_warm_start);
    EXPECT_TRUE(f.used_warm_start);
    EXPECT_LE((f.X - ref.X).norm(), 1e-10 * ref.X.norm());
    EXPECT_LE((d.X - ref.X).norm(), 1e-10 * ref.X.norm());
  }
}

TEST(CareWarm, FallsBackWhenX0IsNotStabilising) {
  // a = 1, b = 1, q = 0, r = 1: x = 0 solves the CARE but leaves the closed
  // loop at +1; Newton from X0 = 0 converges to it at once. The check on the
  // closed loop rejects it and the Schur path returns the stabilising x = 2.
  const MatrixXd A = MatrixXd::Constant(1, 1, 1.0), B = A, Q = MatrixXd::Zero(1, 1), R = B;
  const CareResult w = SolveCareWarm(A, B, Q, R, MatrixXd::Zero(1, 1));
  ASSERT_EQ(w.status, CareStatus::kSuccess) << w.message;
  EXPECT_TRUE(w.fell_back);
  EXPECT_FALSE(w.used_warm_start);
  EXPECT_NEAR(w.X(0, 0), 2.0, 1e-14);
  FixedCareSolver<1, 1> fixed;
  const auto& f = fixed.SolveWarm(A, B, Q, R, Eigen::Matrix<double, 1, 1>::Zero());
  ASSERT_EQ(f.status, CareStatus::kSuccess) << f.message;
  EXPECT_TRUE(f.fell_back);
  EXPECT_FALSE(f.used_warm_start);
  EXPECT_NEAR(f.X(0, 0), 2.0, 1e-14);
}

TEST(CareWarm, FallsBackOnNonFiniteX0AndOnTheIterationCap) {
  std::mt19937_64 rng(13);
  const Problem p = RandomProblem(rng, 6, 2);
  const CareResult ref = SolveCare(p.A, p.B, p.Q, p.R);
  ASSERT_EQ(ref.status, CareStatus::kSuccess);
  MatrixXd X0 = ref.X;
  X0(2, 3) = std::numeric_limits<double>::quiet_NaN();
  const CareResult nan = SolveCareWarm(p.A, p.B, p.Q, p.R, X0);
  ASSERT_EQ(nan.status, CareStatus::kSuccess);
  EXPECT_TRUE(nan.fell_back);
  EXPECT_EQ(nan.newton_iterations, 0);
  EXPECT_EQ(nan.X, ref.X);

  CareOptions one_step;
  one_step.max_newton_iterations = 1;
  const MatrixXd far = 3.0 * ref.X;  // stabilising, but one step is not enough
  const CareResult capped = SolveCareWarm(p.A, p.B, p.Q, p.R, far, one_step);
  ASSERT_EQ(capped.status, CareStatus::kSuccess);
  EXPECT_TRUE(capped.fell_back);
  EXPECT_EQ(capped.newton_iterations, 1);
  EXPECT_EQ(capped.X, ref.X);  // the same Schur path as SolveCare
  FixedCareSolver<6, 2> fixed(one_step);
  const auto& f = fixed.SolveWarm(p.A, p.B, p.Q, p.R, far);
  ASSERT_EQ(f.status, CareStatus::kSuccess);
  EXPECT_TRUE(f.fell_back);
  EXPECT_LE((f.X - ref.X).norm(), 1e-12 * ref.X.norm());
  // With the default cap the same start converges on the warm path.
  const CareResult free = SolveCareWarm(p.A, p.B, p.Q, p.R, far);
  ASSERT_EQ(free.status, CareStatus::kSuccess);
  EXPECT_TRUE(free.used_warm_start);
  EXPECT_LE((free.X - ref.X).norm(), 1e-10 * ref.X.norm());
}

TEST(CareWarm, UnstableStartStillEndsStabilising) {
  // X0 = -10 I makes A - B K0 strongly unstable. Whatever path produces the
  // answer, it must be the stabilising solution.
  std::mt19937_64 rng(17);
  FixedCareSolver<6, 2> fixed;
  for (int trial = 0; trial < 10; ++trial) {
    const Problem p = RandomProblem(rng, 6, 2);
    const CareResult ref = SolveCare(p.A, p.B, p.Q, p.R);
    ASSERT_EQ(ref.status, CareStatus::kSuccess);
    const MatrixXd X0 = -10.0 * MatrixXd::Identity(6, 6);
    const CareResult w = SolveCareWarm(p.A, p.B, p.Q, p.R, X0);
    ASSERT_NO_FATAL_FAILURE(ExpectStabilising(w, p.A, p.B));
    EXPECT_LE((w.X - ref.X).norm(), 1e-9 * ref.X.norm());
    const auto& f = fixed.SolveWarm(p.A, p.B, p.Q, p.R, X0);
    ASSERT_EQ(f.status, CareStatus::kSuccess);
    EXPECT_LE((f.X - ref.X).norm(), 1e-9 * ref.X.norm());
  }
}

// ---------------------------------------------------------------------------
// Failure statuses.

struct Small {
  MatrixXd A, B, Q, R;
  Small() : A(2, 2), B(2, 1), Q(MatrixXd::Identity(2, 2)), R(MatrixXd::Identity(1, 1)) {
    A << 0, 1, 0, 0;
    B << 0, 1;
  }
};

void ExpectStatus(const CareResult& r, CareStatus s, const std::string& context) {
  EXPECT_EQ(r.status, s) << context << ": got " << CareStatusName(r.status) << ": " << r.message;
  if (s != CareStatus::kSuccess) {
    EXPECT_FALSE(r.message.empty()) << context;
    EXPECT_EQ(r.X.size(), 0) << context;
    EXPECT_EQ(r.K.size(), 0) << context;
  }
}

TEST(CareStatusTest, BadDimensions) {
  Small s;
  ExpectStatus(SolveCare(MatrixXd(2, 3), s.B, s.Q, s.R), CareStatus::kBadDimensions, "A 2x3");
  ExpectStatus(SolveCare(MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(0, 0), s.R),
               CareStatus::kBadDimensions, "n = 0");
  ExpectStatus(SolveCare(s.A, MatrixXd::Ones(3, 1), s.Q, s.R), CareStatus::kBadDimensions,
               "B 3x1");
  ExpectStatus(SolveCare(s.A, MatrixXd::Ones(2, 0), s.Q, MatrixXd(0, 0)),
               CareStatus::kBadDimensions, "m = 0");
  ExpectStatus(SolveCare(s.A, s.B, MatrixXd::Identity(3, 3), s.R), CareStatus::kBadDimensions,
               "Q 3x3");
  ExpectStatus(SolveCare(s.A, s.B, s.Q, MatrixXd::Identity(2, 2)), CareStatus::kBadDimensions,
               "R 2x2");
  ExpectStatus(SolveCareWarm(s.A, s.B, s.Q, s.R, MatrixXd::Identity(3, 3)),
               CareStatus::kBadDimensions, "X0 3x3");
  EXPECT_TRUE(std::isnan(SolveCare(MatrixXd(2, 3), s.B, s.Q, s.R).residual));
}

TEST(CareStatusTest, NonFiniteInput) {
  for (int which = 0; which < 4; ++which) {
    for (double bad : {std::numeric_limits<double>::quiet_NaN(),
                       std::numeric_limits<double>::infinity()}) {
      Small s;
      MatrixXd* m[] = {&s.A, &s.B, &s.Q, &s.R};
      (*m[which])(0, 0) = bad;
      const std::string what = std::string("ABQR").substr(which, 1);
      const CareResult r = SolveCare(s.A, s.B, s.Q, s.R);
      ExpectStatus(r, CareStatus::kNonFiniteInput, what);
      EXPECT_NE(r.message.find(what), std::string::npos) << r.message;
      FixedCareSolver<2, 1> fixed;
      EXPECT_EQ(fixed.Solve(s.A, s.B, s.Q, s.R).status, CareStatus::kNonFiniteInput);
      EXPECT_EQ(fixed.SolveWarm(s.A, s.B, s.Q, s.R, Eigen::Matrix2d::Identity()).status,
                CareStatus::kNonFiniteInput);
    }
  }
}

TEST(CareStatusTest, RNotPositiveDefinite) {
  Small s;
  ExpectStatus(SolveCare(s.A, s.B, s.Q, -s.R), CareStatus::kRNotPositiveDefinite, "R = -1");
  ExpectStatus(SolveCare(s.A, s.B, s.Q, MatrixXd::Zero(1, 1)), CareStatus::kRNotPositiveDefinite,
               "R = 0");
  MatrixXd B2 = MatrixXd::Identity(2, 2), R2(2, 2);
  R2 << 1, 2, 2, 1;  // symmetric, indefinite
  ExpectStatus(SolveCare(s.A, B2, s.Q, R2), CareStatus::kRNotPositiveDefinite, "R indefinite");
  R2 << 2, 1, 0, 2;  // not symmetric
  const CareResult r = SolveCare(s.A, B2, s.Q, R2);
  ExpectStatus(r, CareStatus::kRNotPositiveDefinite, "R not symmetric");
  EXPECT_NE(r.message.find("symmetric"), std::string::npos);
  FixedCareSolver<2, 1> fixed;
  EXPECT_EQ(fixed.Solve(s.A, s.B, s.Q, -s.R).status, CareStatus::kRNotPositiveDefinite);
  EXPECT_EQ(fixed.SolveWarm(s.A, s.B, s.Q, -s.R, Eigen::Matrix2d::Identity()).status,
            CareStatus::kRNotPositiveDefinite);
}

TEST(CareStatusTest, QNotSymmetricPsd) {
  Small s;
  ExpectStatus(SolveCare(s.A, s.B, -s.Q, s.R), CareStatus::kQNotSymmetricPsd, "Q = -I");
  MatrixXd Q(2, 2);
  Q << 0, 1, 1, 0;  // zero diagonal, indefinite
  ExpectStatus(SolveCare(s.A, s.B, Q, s.R), CareStatus::kQNotSymmetricPsd, "Q = [0 1; 1 0]");
  Q << 1, 0, 0, -1e-6;  // slightly indefinite
  ExpectStatus(SolveCare(s.A, s.B, Q, s.R), CareStatus::kQNotSymmetricPsd, "Q = diag(1, -1e-6)");
  Q << 1, 0.5, 0.4, 1;  // not symmetric
  ExpectStatus(SolveCare(s.A, s.B, Q, s.R), CareStatus::kQNotSymmetricPsd, "Q not symmetric");
  Q << 1, 1, 1, 1;  // PSD, singular: fine
  ExpectStatus(SolveCare(s.A, s.B, Q, s.R), CareStatus::kSuccess, "Q = [1 1; 1 1]");
  FixedCareSolver<2, 1> fixed;
  EXPECT_EQ(fixed.Solve(s.A, s.B, -s.Q, s.R).status, CareStatus::kQNotSymmetricPsd);
  // The fixed solver caches the PSD check of the last Q: a new Q is checked again.
  EXPECT_EQ(fixed.Solve(s.A, s.B, s.Q, s.R).status, CareStatus::kSuccess);
  EXPECT_EQ(fixed.Solve(s.A, s.B, -s.Q, s.R).status, CareStatus::kQNotSymmetricPsd);
}

TEST(CareStatusTest, NotStabilizable) {
  // An unstable mode (lambda = 1) that B does not reach.
  MatrixXd A(2, 2), B(2, 1);
  A << 1, 0, 0, -1;
  B << 0, 1;
  const MatrixXd Q = MatrixXd::Identity(2, 2), R = MatrixXd::Identity(1, 1);
  const CareResult r = SolveCare(A, B, Q, R);
  ExpectStatus(r, CareStatus::kNotStabilizable, "uncontrollable lambda = 1");
  EXPECT_NE(r.message.find("lambda = 1"), std::string::npos) << r.message;
  FixedCareSolver<2, 1> fixed;
  EXPECT_EQ(fixed.Solve(A, B, Q, R).status, CareStatus::kNotStabilizable)
      << fixed.result().message;
  EXPECT_EQ(fixed.SolveWarm(A, B, Q, R, Eigen::Matrix2d::Identity()).status,
            CareStatus::kNotStabilizable);
  // The same, hidden by a rotation of the state.
  Eigen::Matrix2d T;
  T << std::cos(0.3), -std::sin(0.3), std::sin(0.3), std::cos(0.3);
  ExpectStatus(SolveCare(T * A * T.transpose(), T * B, Q, R), CareStatus::kNotStabilizable,
               "rotated");
  // Uncontrollable modes on the imaginary axis (+-2i).
  MatrixXd A3 = MatrixXd::Zero(3, 3), B3(3, 1);
  A3(0, 1) = 2;
  A3(1, 0) = -2;
  A3(2, 2) = -1;
  B3 << 0, 0, 1;
  ExpectStatus(SolveCare(A3, B3, MatrixXd::Identity(3, 3), R), CareStatus::kNotStabilizable,
               "uncontrollable +-2i");
  // An uncontrollable but stable mode is fine.
  A << -1, 0, 0, 1;
  ExpectStatus(SolveCare(A, B, Q, R), CareStatus::kSuccess, "uncontrollable lambda = -1");
}

TEST(CareStatusTest, NoStabilizingSolution) {
  // Controllable oscillator (+-i) with Q = 0: the modes on the imaginary axis
  // are unobservable, the Hamiltonian has eigenvalues on the axis.
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, -1, 0;
  B << 0, 1;
  const MatrixXd Q = MatrixXd::Zero(2, 2), R = MatrixXd::Identity(1, 1);
  ExpectStatus(SolveCare(A, B, Q, R), CareStatus::kNoStabilizingSolution, "oscillator, Q = 0");
  // Integrator with q = 0: Hamiltonian eigenvalues 0, 0.
  const MatrixXd z = MatrixXd::Zero(1, 1), one = MatrixXd::Identity(1, 1);
  ExpectStatus(SolveCare(z, one, z, one), CareStatus::kNoStabilizingSolution, "integrator, q = 0");
  FixedCareSolver<2, 1> fixed;
  EXPECT_EQ(fixed.Solve(A, B, Q, R).status, CareStatus::kNoStabilizingSolution)
      << fixed.result().message;
  EXPECT_EQ(fixed.SolveWarm(A, B, Q, R, Eigen::Matrix2d::Identity()).status,
            CareStatus::kNoStabilizingSolution);
  EXPECT_EQ(fixed.result().X, Eigen::Matrix2d::Zero());
}

TEST(CareStatusTest, NumericalFailureWhenTheResidualIsAboveTheBound) {
  // A bound below what double precision can reach turns a good solve into a
  // rejected one: the residual is reported, X is not.
  Small s;
  CareOptions strict;
  strict.max_relative_residual = 1e-300;
  const CareResult r = SolveCare(s.A, s.B, s.Q + 0.3 * MatrixXd::Ones(2, 2), s.R, strict);
  if (r.residual == 0) GTEST_SKIP() << "residual exactly 0 for this case";
  ExpectStatus(r, CareStatus::kNumericalFailure, "strict bound");
  EXPECT_TRUE(std::isfinite(r.residual));
  EXPECT_NE(r.message.find("residual"), std::string::npos);
}

TEST(CareStatusTest, NamesAndOptions) {
  EXPECT_STREQ(CareStatusName(CareStatus::kSuccess), "success");
  EXPECT_STREQ(CareStatusName(CareStatus::kNotStabilizable), "not_stabilizable");
  EXPECT_STREQ(CareStatusName(CareStatus::kNoStabilizingSolution), "no_stabilizing_solution");
  CareOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.max_newton_iterations = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("max_newton_iterations"), std::string::npos);
}

// ---------------------------------------------------------------------------
// No heap in the fixed-size solver.

TEST(CareFixed, SolveAndSolveWarmDoNotAllocate) {
  if (!testing::HeapCounterAvailable()) GTEST_SKIP() << "heap counter off (sanitizer build)";
  const Equilibrium eq = ComputeEquilibrium(NominalParameters(), 0.1, 0.2);
  ASSERT_TRUE(eq.converged);
  const TrmsProblem t = TrmsAt(eq.x, eq.u);
  StateVector x1 = eq.x;
  x1(kDAlphaV) = 0.3;
  const TrmsProblem t1 = TrmsAt(x1, eq.u);
  Eigen::Matrix<double, 6, 6> A_bad = Eigen::Matrix<double, 6, 6>::Zero();
  A_bad(0, 0) = 1;  // unstable mode that B below does not reach
  Eigen::Matrix<double, 6, 2> B_bad = Eigen::Matrix<double, 6, 2>::Zero();
  B_bad(1, 0) = B_bad(2, 1) = 1;
  // Three undamped oscillators (+-i, +-2i, +-3i), controllable from B_osc.
  Eigen::Matrix<double, 6, 6> A_osc = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 2> B_osc;
  for (int k = 0; k < 3; ++k) {
    A_osc(2 * k, 2 * k + 1) = k + 1;
    A_osc(2 * k + 1, 2 * k) = -(k + 1);
  }
  B_osc << 1, 0, 0.3, 1, 0.7, 0.2, 0, 0.9, 0.5, 0.5, 0.1, 0.8;

  auto solver = std::make_unique<FixedCareSolver<6, 2>>();  // construction may allocate
  long counts[7] = {};
  long mark = testing::HeapAllocations();
  auto count = [&](int i) {
    counts[i] = testing::HeapAllocations() - mark;
    mark = testing::HeapAllocations();
  };
  const CareStatus cold = solver->Solve(t.A, t.B, t.Q, t.R).status;  // the very first call
  count(0);
  const Eigen::Matrix<double, 6, 6> X = solver->result().X;
  const auto& warm = solver->SolveWarm(t1.A, t1.B, t1.Q, t1.R, X);
  const bool warm_ok = warm.used_warm_start && warm.status == CareStatus::kSuccess;
  count(1);
  // X0 = -100 X makes the first gain destabilising.
  const CareStatus unstable_start = solver->SolveWarm(t1.A, t1.B, t1.Q, t1.R, -100 * X).status;
  count(2);
  const bool nan_fallback =
      solver->SolveWarm(t.A, t.B, t.Q, t.R, X * std::numeric_limits<double>::quiet_NaN())
          .fell_back;
  count(3);
  // Failure paths: the PBH diagnosis and the status messages.
  const CareStatus not_stabilizable = solver->Solve(A_bad, B_bad, t.Q, t.R).status;
  count(4);
  const CareStatus no_solution =
      solver->Solve(A_osc, B_osc, Eigen::Matrix<double, 6, 6>::Zero(), t.R).status;
  count(5);
  const CareStatus bad_r = solver->Solve(t.A, t.B, t.Q, -t.R).status;
  count(6);
  const char* what[] = {"cold Solve",       "SolveWarm",        "SolveWarm, unstable X0",
                        "SolveWarm, NaN X0", "not stabilisable", "no stabilising solution",
                        "R not SPD"};
  for (int i = 0; i < 7; ++i) EXPECT_EQ(counts[i], 0) << what[i];
  EXPECT_EQ(cold, CareStatus::kSuccess);
  EXPECT_TRUE(warm_ok);
  EXPECT_EQ(unstable_start, CareStatus::kSuccess);
  EXPECT_TRUE(nan_fallback);
  EXPECT_EQ(not_stabilizable, CareStatus::kNotStabilizable);
  EXPECT_EQ(no_solution, CareStatus::kNoStabilizingSolution);
  EXPECT_EQ(bad_r, CareStatus::kRNotPositiveDefinite);
}

// ---------------------------------------------------------------------------
// CAREX (Benner, Laub, Mehrmann 1995), as in SciPy's test_solvers.py
// TestSolveContinuousAre: for each case not known to fail, SciPy asserts
//   assert_array_almost_equal(x a + a' x + q - x b solve(r, b' x), 0, decimal=min_decimal),
// i.e. every entry of that residual below 1.5 10^-min_decimal. The cases
// (data and min_decimal) are read from tests/data/carex_cases.json (see
// tests/data/README.md); a missing file is a failure, not a skip.

MatrixXd JsonMatrix(const nlohmann::json& v) {
  MatrixXd m(v.size(), v[0].size());
  for (size_t i = 0; i < v.size(); ++i) {
    for (size_t j = 0; j < v[i].size(); ++j) m(i, j) = v[i][j].get<double>();
  }
  return m;
}

TEST(Carex, MeetsSciPyAccuracy) {
  const std::string path = std::string(TRMS_SOURCE_DIR) + "/tests/data/carex_cases.json";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path << " not found: the CAREX data ships with the repository";
  const nlohmann::json cases = nlohmann::json::parse(in);
  ASSERT_TRUE(cases.is_array());
  ASSERT_GE(cases.size(), 20u);
  // SciPy checks Q for symmetry only; CAREX 3's Q is indefinite as printed
  // (rounded data). The default options reject such a Q, which is checked
  // below; the accuracy comparison runs with SciPy's semantics.
  CareOptions scipy_like;
  scipy_like.q_psd_tolerance = std::numeric_limits<double>::infinity();
  // SciPy's algorithm alone (no Newton refinement): it must pass SciPy's
  // own bounds too, or the Schur step is not a faithful reproduction.
  CareOptions bare = scipy_like;
  bare.max_refinement_steps = 0;
  std::printf("  %-48s %4s %4s %8s %9s %9s %10s %6s  %s\n", "case", "n", "m", "needed",
              "max|res|", "(bare)", "rel.res", "t[ms]", "status");
  for (const auto& c : cases) {
    const std::string name = c["name"].get<std::string>();
    const MatrixXd A = JsonMatrix(c["A"]), B = JsonMatrix(c["B"]);
    const MatrixXd Q = JsonMatrix(c["Q"]), R = JsonMatrix(c["R"]);
    const bool known_fail = c["known_fail"].get<bool>();
    const Eigen::VectorXd q_eig = Eigen::SelfAdjointEigenSolver<MatrixXd>(Q).eigenvalues();
    const bool q_indefinite = q_eig(0) < -1e-11 * q_eig.cwiseAbs().maxCoeff();
    const auto t0 = std::chrono::steady_clock::now();
    const CareResult r = SolveCare(A, B, Q, R, scipy_like);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const double max_res =
        r.status == CareStatus::kSuccess ? MaxAbsResidual(A, B, Q, R, r.X) : NAN;
    double bare_res = NAN;
    CareStatus bare_status = CareStatus::kSuccess;
    if (!known_fail) {  // (the known failures include the slow n = 421 case)
      const CareResult b = SolveCare(A, B, Q, R, bare);
      bare_status = b.status;
      if (b.status == CareStatus::kSuccess) bare_res = MaxAbsResidual(A, B, Q, R, b.X);
    }
    std::string needed = "-";
    if (!known_fail) needed = "1.5e-" + std::to_string(c["min_decimal"].get<int>());
    std::printf("  %-48s %4ld %4ld %8s %9.2e %9.2e %10.2e %6.1f  %s%s%s\n", name.c_str(),
                static_cast<long>(A.rows()), static_cast<long>(B.cols()), needed.c_str(),
                max_res, bare_res, r.residual, ms, CareStatusName(r.status),
                known_fail ? " (SciPy: " : "",
                known_fail ? (c["known_fail_reason"].get<std::string>() + ")").c_str() : "");
    if (q_indefinite) {
      std::printf("    (Q indefinite: smallest eigenvalue %.3g; default options say %s)\n",
                  q_eig(0), CareStatusName(SolveCare(A, B, Q, R).status));
      EXPECT_EQ(SolveCare(A, B, Q, R).status, CareStatus::kQNotSymmetricPsd) << name;
    }
    if (!known_fail) {
      ASSERT_EQ(r.status, CareStatus::kSuccess) << name << ": " << r.message;
      const double bound = 1.5 * std::pow(10.0, -c["min_decimal"].get<int>());
      EXPECT_LT(max_res, bound) << name;
      EXPECT_EQ(bare_status, CareStatus::kSuccess) << name;
      EXPECT_LT(bare_res, bound) << name << " (Schur step without refinement)";
      EXPECT_LT(r.closed_loop_eigenvalues.real().maxCoeff(), 0.0) << name;
    } else {
      // SciPy marks these xfail ("bad residual accuracy"); no accuracy is
      // claimed here either. What must hold: a status is reported, and a
      // success is finite, symmetric and stabilising by its own check.
      if (r.status == CareStatus::kSuccess) {
        EXPECT_TRUE(r.X.allFinite()) << name;
        EXPECT_TRUE(std::isfinite(r.residual)) << name;
        EXPECT_LT(r.closed_loop_eigenvalues.real().maxCoeff(), 0.0) << name;
      } else {
        EXPECT_FALSE(r.message.empty()) << name;
      }
    }
  }
}

}  // namespace
}  // namespace trms

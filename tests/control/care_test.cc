// The CARE solver (trms/care.h): analytic cases, random and badly scaled
// systems. The fixed-size solver and the warm path, the failure statuses
// and the CAREX collection have units of their own (care_warm_test.cc,
// care_status_test.cc, carex_test.cc); helpers in care_test_util.h.
#include "trms/care.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "care_test_util.h"

namespace trms {
namespace care_test {
namespace {

using Eigen::MatrixXd;
using testing::Embed;
using testing::Embedded;
using testing::ExpectStabilising;
using testing::kTargetResidual;
using testing::MaxAbsResidual;
using testing::Problem;
using testing::RandomProblem;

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

    // The fixed-size solver, on the case embedded in a 6-state, 2-input problem.
    const Embedded e = Embed(A, B, Q, R);
    FixedCareSolver<6, 2> fixed;
    const auto& f = fixed.Solve(e.A, e.B, e.Q, e.R);
    ASSERT_EQ(f.status, CareStatus::kSuccess) << f.message;
    EXPECT_NEAR(f.X(0, 0), x, 1e-13 * std::abs(x)) << "a=" << c[0] << " b=" << c[1];
    EXPECT_LE((f.X.bottomRightCorner(5, 5) - e.Xo).norm(), 1e-13 * e.Xo.norm());
    EXPECT_LE(f.X.bottomLeftCorner(5, 1).norm(), 1e-13 * f.X.norm());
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
  // A singular X defeats the Cholesky certificate: the eigenvalue check decides.
  const Embedded e = Embed(A, B, Q, R);
  FixedCareSolver<6, 2> fixed;
  const auto& f = fixed.Solve(e.A, e.B, e.Q, e.R);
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

    const Embedded e = Embed(A, B, Q, R);
    FixedCareSolver<6, 2> fixed;
    const auto& f = fixed.Solve(e.A, e.B, e.Q, e.R);
    ASSERT_EQ(f.status, CareStatus::kSuccess) << f.message;
    EXPECT_LE((f.X.topLeftCorner(2, 2) - X).norm(), 1e-13 * X.norm());
    const auto& g = fixed.SolveWarm(e.A, e.B, e.Q, e.R, e.WithOtherBlock(1.01 * X));
    ASSERT_EQ(g.status, CareStatus::kSuccess) << g.message;
    EXPECT_TRUE(g.used_warm_start);
    EXPECT_LE((g.X.topLeftCorner(2, 2) - X).norm(), 1e-13 * X.norm());
  }
}

// ---------------------------------------------------------------------------
// Random and badly scaled systems.

double ControllabilityCondition(const MatrixXd& A, const MatrixXd& B) {
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  MatrixXd C(n, n * m), P = B;
  for (int k = 0; k < n; ++k, P = A * P) C.middleCols(k * m, m) = P;
  const Eigen::VectorXd sv = testing::SingularValues(C);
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
        EXPECT_GE(testing::SymmetricEigenvalues(r.X)(0),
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

}  // namespace
}  // namespace care_test
}  // namespace trms

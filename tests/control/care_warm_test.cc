// The CARE solver (trms/care.h): the fixed-size solver against the dynamic
// one, the warm (Newton-Kleinman) path against the robust (Schur) path, and
// the fixed-size solver's heap use.
#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "care_test_util.h"
#include "heap_counter.h"
#include "trms/care.h"
#include "trms/model.h"

namespace trms {
namespace care_warm_test {
namespace {

using Eigen::MatrixXd;
using testing::ExpectStabilising;
using testing::Problem;
using testing::RandomMatrix;
using testing::RandomProblem;
using testing::TrmsAt;
using testing::TrmsProblem;

// ---------------------------------------------------------------------------
// The fixed-size solver against the dynamic one.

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

// ---------------------------------------------------------------------------
// Warm path.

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
  // Embedded in a 6-state, 2-input problem; X0 = 0 also stabilises the other,
  // stable block, so only the scalar block's Newton limit is rejected.
  const testing::Embedded e = testing::Embed(A, B, Q, R);
  FixedCareSolver<6, 2> fixed;
  const auto& f = fixed.SolveWarm(e.A, e.B, e.Q, e.R, StateMatrix::Zero());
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

}  // namespace
}  // namespace care_warm_test
}  // namespace trms

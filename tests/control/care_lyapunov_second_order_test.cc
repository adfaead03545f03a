// The fixed-size CARE solver's Lyapunov solve in 18 unknowns for Ac with the
// second-order structure [0 I 0; G H] (SolveLyapunovSecondOrder,
// control/src/care_impl.h) against the 21-unknown elimination. A unit of its
// own: with the Bartels-Stewart tests (care_lyapunov_test.cc) the unit needed
// 1.7 GB of compiler memory.
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "care_impl.h"
#include "care_lyapunov_util.h"

namespace trms::care_detail {
namespace care_lyapunov_second_order_test {
namespace {

using lyapunov_test_util::ExpectSolution;
using Ws = lyapunov_test_util::Ws<6>;

Eigen::Matrix<double, 6, 6> Random(std::mt19937_64& rng) { return lyapunov_test_util::Random<6>(rng); }

// Ac with the second-order structure (rows 0, 1 the unit rows e_2', e_3'):
// the 18-unknown solve against the 21-unknown elimination.
Eigen::Matrix<double, 6, 6> WithPositionRows(Eigen::Matrix<double, 6, 6> Ac) {
  Ac.topRows<2>().setZero();
  Ac(0, 2) = Ac(1, 3) = 1;
  return Ac;
}

void ExpectSecondOrderSolves(const Eigen::Matrix<double, 6, 6>& Ac,
                             const Eigen::Matrix<double, 6, 6>& W) {
  Ws elimination, reduced;
  elimination.Ac = reduced.Ac = Ac;
  elimination.W = reduced.W = W;
  ASSERT_TRUE(HasPositionRows(reduced.Ac));
  ASSERT_TRUE(SolveLyapunovElimination(elimination));
  ASSERT_TRUE(SolveLyapunovSecondOrder(reduced));
  ExpectSolution<6>(Ac, W, reduced.X, elimination.X);
}

TEST(FixedLyapunov, SecondOrderSolveAgreesWithEliminationOnDampedMatrices) {
  std::mt19937_64 rng(15);
  for (int trial = 0; trial < 50; ++trial) {
    // A random [0 I 0; G H] with a restoring and damping feedback in the last
    // four rows (as A - B K for a stabilising K).
    Eigen::Matrix<double, 6, 6> Ac = WithPositionRows(Random(rng));
    Ac.bottomRows<4>().leftCols<2>() -= 2 * Eigen::Matrix<double, 4, 2>::Identity();
    Ac.bottomRows<4>().rightCols<4>() -= 3 * Eigen::Matrix4d::Identity();
    const Eigen::Matrix<double, 6, 6> G = Random(rng);
    ASSERT_NO_FATAL_FAILURE(ExpectSecondOrderSolves(Ac, G * G.transpose())) << "trial " << trial;
  }
}

TEST(FixedLyapunov, SecondOrderSolveAgreesWithEliminationOnUnstableMatrices) {
  std::mt19937_64 rng(16);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix<double, 6, 6> Ac = WithPositionRows(Random(rng)), G = Random(rng);
    ASSERT_NO_FATAL_FAILURE(ExpectSecondOrderSolves(Ac, G + G.transpose())) << "trial " << trial;
  }
}

TEST(FixedLyapunov, SolveLyapunovTakesTheSecondOrderSolveOnlyForItsStructure) {
  std::mt19937_64 rng(17);
  const Eigen::Matrix<double, 6, 6> G = Random(rng);
  Ws ws;
  ws.Ac = WithPositionRows(Random(rng));
  ws.W = G * G.transpose();
  EXPECT_TRUE(HasPositionRows(ws.Ac));
  ws.Ac(1, 0) = 1e-300;  // no longer a unit row: the full elimination
  EXPECT_FALSE(HasPositionRows(ws.Ac));
  ASSERT_TRUE(SolveLyapunov(ws));
  const double scale = 2 * ws.Ac.norm() * ws.X.norm() + ws.W.norm();
  EXPECT_LE((ws.Ac.transpose() * ws.X + ws.X * ws.Ac + ws.W).norm(), 1e-14 * scale);
}

TEST(FixedLyapunov, SecondOrderSolveRejectsSingularEquations) {
  // lambda = 0 (a position with no restoring force, no damping): Ac's
  // eigenvalues include +-lambda pairs summing to zero.
  Eigen::Matrix<double, 6, 6> Ac = Eigen::Matrix<double, 6, 6>::Zero();
  Ac(0, 2) = Ac(1, 3) = 1;
  Ac(2, 2) = -1;  // pitch damped, yaw a free double integrator
  Ac(4, 4) = -2;
  Ac(5, 5) = -3;
  Ws ws;
  ws.Ac = Ac;
  ws.W = Eigen::Matrix<double, 6, 6>::Identity();
  EXPECT_FALSE(SolveLyapunovSecondOrder(ws));
}

}  // namespace
}  // namespace care_lyapunov_second_order_test
}  // namespace trms::care_detail

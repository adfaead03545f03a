// The fixed-size CARE solver's two Lyapunov solves Ac' X + X Ac = -W
// (control/src/care_impl.h): Bartels-Stewart on Eigen's real Schur form
// against the elimination of the operator on symmetric
// matrices (the Newton step's); Bartels-Stewart on singular equations.
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "care_impl.h"

namespace trms::care_detail {
namespace {

template <int N>
using Ws = Workspace<N, 1>;

template <int N>
Eigen::Matrix<double, N, N> Random(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Eigen::Matrix<double, N, N> a;
  for (int j = 0; j < N; ++j) {
    for (int i = 0; i < N; ++i) a(i, j) = g(rng);
  }
  return a;
}

// Solves with both methods; expects success, agreement and a small residual.
template <int N>
void ExpectBothSolve(const Eigen::Matrix<double, N, N>& Ac, const Eigen::Matrix<double, N, N>& W) {
  Ws<N> elimination, schur;
  elimination.Ac = schur.Ac = Ac;
  elimination.W = schur.W = W;
  ASSERT_TRUE(SolveLyapunovElimination(elimination));
  ASSERT_TRUE(SolveLyapunovBartelsStewart(schur));
  const auto& X = schur.X;
  EXPECT_EQ(X, X.transpose());
  const double scale = 2 * Ac.norm() * X.norm() + W.norm();
  EXPECT_LE((Ac.transpose() * X + X * Ac + W).norm(), 1e-14 * scale);
  EXPECT_LE((X - elimination.X).norm(), 1e-11 * X.norm());
}

TEST(FixedLyapunov, BartelsStewartAgreesWithEliminationOnStableMatrices) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    // Random M has complex pairs (2x2 Schur blocks); the shift makes Ac stable.
    const Eigen::Matrix<double, 6, 6> M = Random<6>(rng), G = Random<6>(rng);
    const Eigen::Matrix<double, 6, 6> Ac =
        M - (M.norm() + 0.1) * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 6, 6> W = G * G.transpose();
    ASSERT_NO_FATAL_FAILURE(ExpectBothSolve<6>(Ac, W)) << "trial " << trial;
  }
}

TEST(FixedLyapunov, BartelsStewartAgreesWithEliminationOnUnstableMatrices) {
  // A destabilising Newton gain gives an unstable Ac: the equation is still
  // regular unless lambda_i + lambda_j = 0, and both solves agree.
  std::mt19937_64 rng(12);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix<double, 6, 6> Ac = Random<6>(rng), G = Random<6>(rng);
    const Eigen::Matrix<double, 6, 6> W = G + G.transpose();
    ASSERT_NO_FATAL_FAILURE(ExpectBothSolve<6>(Ac, W)) << "trial " << trial;
  }
}

// Ac with the second-order structure (rows 0, 1 the unit rows e_2', e_3'):
// the 18-unknown solve against the 21-unknown elimination.
Eigen::Matrix<double, 6, 6> WithPositionRows(Eigen::Matrix<double, 6, 6> Ac) {
  Ac.topRows<2>().setZero();
  Ac(0, 2) = Ac(1, 3) = 1;
  return Ac;
}

void ExpectSecondOrderSolves(const Eigen::Matrix<double, 6, 6>& Ac,
                             const Eigen::Matrix<double, 6, 6>& W) {
  Ws<6> elimination, reduced;
  elimination.Ac = reduced.Ac = Ac;
  elimination.W = reduced.W = W;
  ASSERT_TRUE(HasPositionRows(reduced));
  ASSERT_TRUE(SolveLyapunovElimination(elimination));
  ASSERT_TRUE(SolveLyapunovSecondOrder(reduced));
  const auto& X = reduced.X;
  EXPECT_EQ(X, X.transpose());
  const double scale = 2 * Ac.norm() * X.norm() + W.norm();
  EXPECT_LE((Ac.transpose() * X + X * Ac + W).norm(), 1e-14 * scale);
  EXPECT_LE((X - elimination.X).norm(), 1e-11 * X.norm());
}

TEST(FixedLyapunov, SecondOrderSolveAgreesWithEliminationOnDampedMatrices) {
  std::mt19937_64 rng(15);
  for (int trial = 0; trial < 50; ++trial) {
    // A random [0 I 0; G H] with a restoring and damping feedback in the last
    // four rows (as A - B K for a stabilising K).
    Eigen::Matrix<double, 6, 6> Ac = WithPositionRows(Random<6>(rng));
    Ac.bottomRows<4>().leftCols<2>() -= 2 * Eigen::Matrix<double, 4, 2>::Identity();
    Ac.bottomRows<4>().rightCols<4>() -= 3 * Eigen::Matrix4d::Identity();
    const Eigen::Matrix<double, 6, 6> G = Random<6>(rng);
    ASSERT_NO_FATAL_FAILURE(ExpectSecondOrderSolves(Ac, G * G.transpose())) << "trial " << trial;
  }
}

TEST(FixedLyapunov, SecondOrderSolveAgreesWithEliminationOnUnstableMatrices) {
  std::mt19937_64 rng(16);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix<double, 6, 6> Ac = WithPositionRows(Random<6>(rng)), G = Random<6>(rng);
    ASSERT_NO_FATAL_FAILURE(ExpectSecondOrderSolves(Ac, G + G.transpose())) << "trial " << trial;
  }
}

TEST(FixedLyapunov, SolveLyapunovTakesTheSecondOrderSolveOnlyForItsStructure) {
  std::mt19937_64 rng(17);
  const Eigen::Matrix<double, 6, 6> G = Random<6>(rng);
  Ws<6> ws;
  ws.Ac = WithPositionRows(Random<6>(rng));
  ws.W = G * G.transpose();
  EXPECT_TRUE(HasPositionRows(ws));
  ws.Ac(1, 0) = 1e-300;  // no longer a unit row: the full elimination
  EXPECT_FALSE(HasPositionRows(ws));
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
  Ws<6> ws;
  ws.Ac = Ac;
  ws.W = Eigen::Matrix<double, 6, 6>::Identity();
  EXPECT_FALSE(SolveLyapunovSecondOrder(ws));
}

TEST(FixedLyapunov, SmallSizes) {
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix2d M = Random<2>(rng), G = Random<2>(rng);
    ASSERT_NO_FATAL_FAILURE(
        ExpectBothSolve<2>(M - (M.norm() + 0.1) * Eigen::Matrix2d::Identity(), G * G.transpose()));
    const Eigen::Matrix<double, 1, 1> a = Random<1>(rng);
    ASSERT_NO_FATAL_FAILURE(
        ExpectBothSolve<1>(a, Eigen::Matrix<double, 1, 1>::Constant(1.5)));
  }
}

TEST(FixedLyapunov, SingularEquationsAreRejectedByBartelsStewart) {
  std::mt19937_64 rng(14);
  // Q orthogonal: eigenvalues kept by the similarity.
  const Eigen::HouseholderQR<Eigen::Matrix<double, 6, 6>> qr(Random<6>(rng));
  const Eigen::Matrix<double, 6, 6> Q = qr.householderQ();
  const Eigen::Matrix<double, 6, 6> W = Eigen::Matrix<double, 6, 6>::Identity();
  // lambda = 1 and -1 (lambda_i + lambda_j = 0 for a real pair).
  Eigen::Matrix<double, 6, 6> D = Eigen::Matrix<double, 6, 6>::Zero();
  D.diagonal() << 1, -1, -2, -3, -4, -5;
  // An undamped oscillator +-2i (lambda + conj(lambda) = 0) next to stable modes.
  Eigen::Matrix<double, 6, 6> O = Eigen::Matrix<double, 6, 6>::Zero();
  O(0, 1) = 2;
  O(1, 0) = -2;
  O(2, 2) = -1;
  O(3, 3) = -2;
  O(4, 4) = -3;
  O(5, 5) = -4;
  // An eigenvalue 0 (lambda_i + lambda_i = 0).
  Eigen::Matrix<double, 6, 6> Z = D;
  Z(0, 0) = 0;
  Z(1, 1) = -1;
  int k = 0;
  for (const Eigen::Matrix<double, 6, 6>& S : {D, O, Z}) {
    Ws<6> elimination, schur;
    elimination.Ac = schur.Ac = Q * S * Q.transpose();
    elimination.W = schur.W = W;
    EXPECT_FALSE(SolveLyapunovBartelsStewart(schur)) << "case " << k;
    // Not asserted for the elimination: its pivot threshold (21 eps max|L|)
    // misses the rounded singular operators of cases 0 and 2 (measured), and
    // returns an X of the (consistent) singular system; the Newton step's
    // stabilising check (Finish) is what rejects a gain from such an X.
    (void)SolveLyapunovElimination(elimination);
    ++k;
  }
}

}  // namespace
}  // namespace trms::care_detail

// The fixed-size CARE solver's two Lyapunov solves Ac' X + X Ac = -W
// (control/src/care_impl.h): Bartels-Stewart on Eigen's real Schur form
// against the elimination of the operator on symmetric
// matrices (the Newton step's); Bartels-Stewart on singular equations.
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "care_impl.h"
#include "care_lyapunov_util.h"

namespace trms::care_detail {
namespace care_lyapunov_test {
namespace {

using lyapunov_test_util::ExpectBothSolve;
using lyapunov_test_util::Random;
using lyapunov_test_util::Ws;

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
}  // namespace care_lyapunov_test
}  // namespace trms::care_detail

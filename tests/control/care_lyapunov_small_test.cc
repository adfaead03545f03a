// The fixed-size Lyapunov solves at n = 2 and n = 1 (care_lyapunov_test.cc has
// n = 6). A unit of its own: with the n = 6 tests the unit needed 1.66 GB of
// compiler memory (each size instantiates Eigen's real Schur form anew).
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "care_impl.h"
#include "care_lyapunov_util.h"

namespace trms::care_detail {
namespace care_lyapunov_small_test {
namespace {

using lyapunov_test_util::ExpectBothSolve;
using lyapunov_test_util::Random;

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

}  // namespace
}  // namespace care_lyapunov_small_test
}  // namespace trms::care_detail

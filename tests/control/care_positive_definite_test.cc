// The CARE certificate's positive-definiteness test (care_impl.h
// PositiveDefinite): the fixed-size Cholesky test against Eigen's LLT, which
// the dynamic sizes (and the fixed ones before) use.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "care_impl.h"
#include "care_test_util.h"

namespace care_positive_definite_test {
namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;

TEST(CarePositiveDefinite, FixedSizeTestAgreesWithEigensLlt) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  int pd = 0, not_pd = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Mat6 F;
    for (int i = 0; i < 36; ++i) F(i) = g(rng);
    // F F' shifted by a multiple of I across the PD boundary.
    Mat6 S = F * F.transpose();
    const double lambda_min = trms::testing::SymmetricEigenvalues(S)(0);
    S.diagonal().array() -= lambda_min + (trial % 2 ? 1 : -1) * (0.01 + std::abs(g(rng)));
    Eigen::LLT<Mat6> unused;
    const bool fixed = trms::care_detail::PositiveDefinite(S, &unused);
    const bool llt = Eigen::LLT<Mat6>(S).info() == Eigen::Success;
    EXPECT_EQ(fixed, llt) << "trial " << trial;
    (fixed ? pd : not_pd) += 1;
    Eigen::MatrixXd D = S;
    Eigen::LLT<Eigen::MatrixXd> dynamic_llt;
    EXPECT_EQ(trms::care_detail::PositiveDefinite(D, &dynamic_llt), llt) << "trial " << trial;
  }
  EXPECT_GT(pd, 500);
  EXPECT_GT(not_pd, 500);
  Mat6 S = Mat6::Identity();
  S(3, 3) = std::numeric_limits<double>::quiet_NaN();
  Eigen::LLT<Mat6> unused;
  EXPECT_FALSE(trms::care_detail::PositiveDefinite(S, &unused));
}

}  // namespace
}  // namespace care_positive_definite_test

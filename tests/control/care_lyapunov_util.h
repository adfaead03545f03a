// Helpers of the Lyapunov tests (care_lyapunov_test.cc): random matrices, and both fixed-size solves
// of Ac' X + X Ac = -W compared.
#pragma once

#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "care_impl.h"

namespace trms::care_detail::lyapunov_test_util {

template <int N>
using Ws = Workspace<N, 1>;

template <int N>
inline Eigen::Matrix<double, N, N> Random(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Eigen::Matrix<double, N, N> a;
  for (int j = 0; j < N; ++j) {
    for (int i = 0; i < N; ++i) a(i, j) = g(rng);
  }
  return a;
}

// X solves Ac' X + X Ac = -W: symmetric, a small residual, and agrees with
// X_ref (another method's solution).
template <int N>
inline void ExpectSolution(const Eigen::Matrix<double, N, N>& Ac, const Eigen::Matrix<double, N, N>& W,
                           const Eigen::Matrix<double, N, N>& X,
                           const Eigen::Matrix<double, N, N>& X_ref) {
  EXPECT_EQ(X, X.transpose());
  const double scale = 2 * Ac.norm() * X.norm() + W.norm();
  EXPECT_LE((Ac.transpose() * X + X * Ac + W).norm(), 1e-14 * scale);
  EXPECT_LE((X - X_ref).norm(), 1e-11 * X.norm());
}

// Solves with both methods; expects success, agreement and a small residual.
template <int N>
inline void ExpectBothSolve(const Eigen::Matrix<double, N, N>& Ac, const Eigen::Matrix<double, N, N>& W) {
  Ws<N> elimination, schur;
  elimination.Ac = schur.Ac = Ac;
  elimination.W = schur.W = W;
  ASSERT_TRUE(SolveLyapunovElimination(elimination));
  ASSERT_TRUE(SolveLyapunovBartelsStewart(schur));
  ExpectSolution<N>(Ac, W, schur.X, elimination.X);
}

}  // namespace trms::care_detail::lyapunov_test_util

// The CARE solver (trms/care.h) on the CAREX benchmark collection against
// SciPy's accuracy requirements.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "care_test_util.h"
#include "trms/care.h"

namespace trms {
namespace carex_test {
namespace {

using Eigen::MatrixXd;
using testing::MaxAbsResidual;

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
    const Eigen::VectorXd q_eig = testing::SymmetricEigenvalues(Q);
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
}  // namespace carex_test
}  // namespace trms

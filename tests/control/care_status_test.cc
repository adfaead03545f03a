// Every failure status of the CARE solver (trms/care.h), dynamic and fixed
// size (the fixed one on the small cases embedded in 6-state, 2-input
// problems: care_test_util.h Embed).
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "trms/care.h"

#include "care_test_util.h"

namespace trms {
namespace care_status_test {
namespace {

using Eigen::MatrixXd;
using testing::Embed;
using testing::Embedded;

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
      const Embedded e = Embed(s.A, s.B, s.Q, s.R);
      FixedCareSolver<6, 2> fixed;
      EXPECT_EQ(fixed.Solve(e.A, e.B, e.Q, e.R).status, CareStatus::kNonFiniteInput) << what;
      EXPECT_EQ(fixed.SolveWarm(e.A, e.B, e.Q, e.R, StateMatrix::Identity()).status,
                CareStatus::kNonFiniteInput)
          << what;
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
  const Embedded e = Embed(s.A, s.B, s.Q, -s.R);
  FixedCareSolver<6, 2> fixed;
  EXPECT_EQ(fixed.Solve(e.A, e.B, e.Q, e.R).status, CareStatus::kRNotPositiveDefinite);
  EXPECT_EQ(fixed.SolveWarm(e.A, e.B, e.Q, e.R, StateMatrix::Identity()).status,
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
  const Embedded bad = Embed(s.A, s.B, -s.Q, s.R), good = Embed(s.A, s.B, s.Q, s.R);
  FixedCareSolver<6, 2> fixed;
  EXPECT_EQ(fixed.Solve(bad.A, bad.B, bad.Q, bad.R).status, CareStatus::kQNotSymmetricPsd);
  // The fixed solver caches the PSD check of the last Q: a new Q is checked again.
  EXPECT_EQ(fixed.Solve(good.A, good.B, good.Q, good.R).status, CareStatus::kSuccess);
  EXPECT_EQ(fixed.Solve(bad.A, bad.B, bad.Q, bad.R).status, CareStatus::kQNotSymmetricPsd);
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
  const Embedded e = Embed(A, B, Q, R);
  FixedCareSolver<6, 2> fixed;
  EXPECT_EQ(fixed.Solve(e.A, e.B, e.Q, e.R).status, CareStatus::kNotStabilizable)
      << fixed.result().message;
  EXPECT_EQ(fixed.SolveWarm(e.A, e.B, e.Q, e.R, StateMatrix::Identity()).status,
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
  const Embedded e = Embed(A, B, Q, R);
  FixedCareSolver<6, 2> fixed;
  EXPECT_EQ(fixed.Solve(e.A, e.B, e.Q, e.R).status, CareStatus::kNoStabilizingSolution)
      << fixed.result().message;
  EXPECT_EQ(fixed.SolveWarm(e.A, e.B, e.Q, e.R, StateMatrix::Identity()).status,
            CareStatus::kNoStabilizingSolution);
  EXPECT_EQ(fixed.result().X, StateMatrix::Zero());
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

}  // namespace
}  // namespace care_status_test
}  // namespace trms

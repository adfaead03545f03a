// SteadyStateMatrix (docs/model.md step 3): the structured path (the TRMS's
// position rows, a 4x4 block) against the general 8x8 LU on the same F, and
// its rcond against the exact 1-norm reciprocal condition number of F_s.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "trms/model.h"
#include "trms/steady_state.h"

namespace steady_state_test {
namespace {

using namespace trms;
using Vector8 = SteadyStateMatrix::Vector8;
using Matrix8 = SteadyStateMatrix::Matrix8;

// 1 / (|F_s|_1 |F_s^-1|_1) with F_s^-1 by a full-pivoting LU: the reference.
double ExactRcond(const Matrix8& Fs) {
  const Matrix8 inv = Fs.fullPivLu().inverse();
  return 1.0 / (Fs.cwiseAbs().colwise().sum().maxCoeff() * inv.cwiseAbs().colwise().sum().maxCoeff());
}

// Linearisations of the nominal model at random tracking states around
// random equilibria, as the controller meets them.
std::vector<Linearization> RandomLinearizations(int count) {
  const Parameters p = NominalParameters();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pitch(-0.5, 0.5), yaw(-1.0, 1.0), rate(-0.5, 0.5);
  std::vector<Linearization> out;
  while (static_cast<int>(out.size()) < count) {
    const Equilibrium eq = ComputeEquilibrium(p, pitch(rng), yaw(rng));
    StateVector x = eq.x;
    x(kDAlphaV) = rate(rng);
    x(kDAlphaH) = rate(rng);
    const Linearization lin = Linearize(p, x, eq.u);
    if (lin.ok) out.push_back(lin);
  }
  return out;
}

TEST(SteadyState, StructuredPathAgreesWithTheGeneralLu) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  for (const Linearization& lin : RandomLinearizations(50)) {
    SteadyStateMatrix fast, general(SteadyStateMatrix::Path::kGeneral);
    const double rc = fast.Factorize(lin.A, lin.B);
    const double rc_general = general.Factorize(lin.A, lin.B);
    ASSERT_TRUE(fast.structured());
    ASSERT_FALSE(general.structured());
    ASSERT_GT(rc, 0);
    // The structured rcond is the exact value; Eigen's estimate bounds it
    // from above (it under-estimates |F_s^-1|_1).
    EXPECT_NEAR(rc, ExactRcond(fast.Equilibrated()), 1e-12 * rc);
    EXPECT_LE(rc, rc_general * (1 + 1e-12));
    Vector8 rhs;
    for (int i = 0; i < 8; ++i) rhs(i) = g(rng);
    const Vector8 z = fast.Solve(rhs), z_general = general.Solve(rhs);
    EXPECT_LE((z - z_general).norm(), 1e-10 * z_general.norm()) << z.transpose() << "\n"
                                                               << z_general.transpose();
    EXPECT_LE((fast.F() * z - rhs).norm(), 1e-12 * (fast.F().norm() * z.norm() + rhs.norm()));
  }
}

TEST(SteadyState, WithoutThePositionRowsTheGeneralLuIsUsed) {
  Linearization lin = RandomLinearizations(1)[0];
  lin.A(0, 2) = 0.999;  // no longer the rate
  SteadyStateMatrix ss;
  const double rc = ss.Factorize(lin.A, lin.B);
  EXPECT_FALSE(ss.structured());
  EXPECT_GT(rc, 0);
  Vector8 rhs = Vector8::LinSpaced(8, -1, 1);
  EXPECT_LE((ss.F() * ss.Solve(rhs) - rhs).norm(), 1e-12 * ss.F().norm() * ss.Solve(rhs).norm());
  lin.A(0, 2) = 1.0;
  lin.B(1, 0) = 1e-300;  // an input in a position row
  ss.Factorize(lin.A, lin.B);
  EXPECT_FALSE(ss.structured());
}

TEST(SteadyState, ASingularBlockGivesAZeroOrTinyRcond) {
  Linearization lin = RandomLinearizations(1)[0];
  // The tail input's column a multiple of the main's in rows 2..5: M singular.
  lin.B.col(1) = 2.0 * lin.B.col(0);
  SteadyStateMatrix ss, general(SteadyStateMatrix::Path::kGeneral);
  const double rc = ss.Factorize(lin.A, lin.B);
  EXPECT_TRUE(ss.structured());
  EXPECT_LT(rc, 1e-15);
  EXPECT_LT(general.Factorize(lin.A, lin.B), 1e-15);
  // A zero column of F (no input acts on anything): rcond 0 on both paths.
  lin.B.col(1).setZero();
  EXPECT_EQ(ss.Factorize(lin.A, lin.B), 0.0);
  EXPECT_EQ(general.Factorize(lin.A, lin.B), 0.0);
  // A non-finite entry: rcond 0.
  lin.B(3, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ss.Factorize(lin.A, lin.B), 0.0);
}

}  // namespace
}  // namespace steady_state_test

#include "trms/model.h"

#include <cmath>
#include <random>

#include <ceres/jet.h>
#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "../spectra.h"

namespace trms {
namespace model_test {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Model, HoverMatchesModelMd) {
  const Parameters p = NominalParameters();
  const Equilibrium eq = ComputeEquilibrium(p, 0.0, 0.0);
  ASSERT_TRUE(eq.converged);
  // docs/model.md's reference point (4-5 significant digits as printed there).
  EXPECT_NEAR(eq.x(kOmegaM), 119.58, 0.005);
  EXPECT_NEAR(eq.x(kOmegaT), 141.42, 0.005);
  EXPECT_NEAR(eq.u(kTauM), 1.0594e-2, 0.00005e-2);
  EXPECT_NEAR(eq.u(kTauT), 3.7398e-3, 0.00005e-3);
  StateVector f;
  ASSERT_TRUE(EvaluateModel(p, eq.x, eq.u, DisturbanceVector::Zero(), &f));
  EXPECT_LT(f.cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Model, EquilibriumAwayFromHover) {
  const Parameters p = NominalParameters();
  const Equilibrium eq = ComputeEquilibrium(p, 0.3, -0.4);
  ASSERT_TRUE(eq.converged);
  StateVector f;
  ASSERT_TRUE(EvaluateModel(p, eq.x, eq.u, DisturbanceVector::Zero(), &f));
  EXPECT_LT(f.cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_DOUBLE_EQ(eq.x(kAlphaV), 0.3);
  EXPECT_DOUBLE_EQ(eq.x(kAlphaH), -0.4);
}

TEST(Model, RestWithRotorsOff) {
  const Parameters p = NominalParameters();
  const StateVector x = RestState(p);
  EXPECT_NEAR(x(kAlphaV), -0.18720, 5e-6);  // docs/model.md
  EXPECT_DOUBLE_EQ(x(kAlphaH), -0.4602);
  StateVector f;
  ASSERT_TRUE(EvaluateModel(p, x, InputVector::Zero(), DisturbanceVector::Zero(), &f));
  EXPECT_LT(f.cwiseAbs().maxCoeff(), 1e-14);
  // Pitched away from rest, gravity pulls back.
  StateVector x2 = x;
  x2(kAlphaV) += 0.1;
  ASSERT_TRUE(EvaluateModel(p, x2, InputVector::Zero(), DisturbanceVector::Zero(), &f));
  EXPECT_LT(f(kDAlphaV), 0.0);
}

TEST(Model, MassMatrixSpdOverPitchRange) {
  const Parameters p = NominalParameters();
  for (int k = 0; k <= 1000; ++k) {
    const double av = -kPi / 2 + kPi * k / 1000.0;
    const Eigen::Matrix4d M = MassMatrix(av, p);
    EXPECT_EQ((M - M.transpose()).norm(), 0.0);
    EXPECT_GT(testing::SymmetricEigenvalues(M)(0), 0.0) << "alpha_v = " << av;
  }
}

// The model's structured solve of M a = b against Eigen's Cholesky, and its
// positive-definiteness verdict against Cholesky's, with the inertias varied
// across and beyond the SPD boundary.
TEST(Model, MassMatrixSolveMatchesCholesky) {
  const Parameters nominal = NominalParameters();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u01(0, 1);
  int spd = 0, not_spd = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Parameters p = nominal;
    // Up to 3x off each inertia, the coupling terms with either sign.
    p.a1 = nominal.a1 * 3 * u01(rng);
    p.a2 = nominal.a2 * (6 * u01(rng) - 3);
    p.a3 = nominal.a3 * (6 * u01(rng) - 3);
    p.a4 = nominal.a4 * 3 * u01(rng);
    p.a5 = nominal.a5 * (3 * u01(rng) - 0.5);
    p.a6 = nominal.a6 * (3 * u01(rng) - 0.2);
    p.a7 = nominal.a7 * (3 * u01(rng) - 0.2);
    const double av = -kPi / 2 + kPi * u01(rng);
    const Eigen::Matrix4d M = MassMatrix(av, p);
    const Eigen::Vector4d b = Eigen::Vector4d::Random();
    Eigen::Vector4d a;
    const bool ok = SolveMassMatrix(M, b, &a);
    const Eigen::LLT<Eigen::Matrix4d> llt(M);
    const bool llt_ok = llt.info() == Eigen::Success;
    // Near the boundary the two verdicts may differ by rounding only.
    const double lambda_min = testing::SymmetricEigenvalues(M)(0);
    if (std::abs(lambda_min) > 1e-12 * M.norm()) {
      EXPECT_EQ(ok, llt_ok) << "trial " << trial << ": smallest eigenvalue " << lambda_min;
    }
    if (ok && llt_ok) {
      ++spd;
      const Eigen::Vector4d expected = llt.solve(b);
      EXPECT_LE((M * a - b).norm(), 1e-12 * (M.norm() * a.norm() + b.norm())) << "trial " << trial;
      EXPECT_LE((a - expected).norm(), 1e-8 * expected.norm() / (lambda_min / M.norm())) << trial;
    } else if (!ok && !llt_ok) {
      ++not_spd;
    }
  }
  EXPECT_GT(spd, 200);
  EXPECT_GT(not_spd, 200);
}

TEST(Model, DisturbanceEntersPitchAndYawOnly) {
  const Parameters p = NominalParameters();
  const Equilibrium eq = ComputeEquilibrium(p, 0.0, 0.0);
  StateVector f0, f1;
  ASSERT_TRUE(EvaluateModel(p, eq.x, eq.u, DisturbanceVector(0.01, 0.0), &f1));
  ASSERT_TRUE(EvaluateModel(p, eq.x, eq.u, DisturbanceVector::Zero(), &f0));
  // d_v is a torque on the pitch equation: M * dacc = (d_v, 0, 0, 0).
  Eigen::Vector4d expected = MassMatrix(0.0, p).llt().solve(Eigen::Vector4d(0.01, 0, 0, 0));
  EXPECT_LT(((f1 - f0).tail<4>() - expected).norm(), 1e-12 * expected.norm());
  EXPECT_NE(expected(1), 0.0);  // pitch torque couples into yaw through M
  EXPECT_EQ(f1(0), f0(0));
}

// A and B from autodiff against central finite differences at random states.
TEST(Model, JacobiansMatchCentralDifferences) {
  const Parameters p = NominalParameters();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u01(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    StateVector x;
    x << 0.8 * u01(rng), 1.5 * u01(rng), 2 * u01(rng), 2 * u01(rng), 50 + 150 * (u01(rng) + 1),
        100 * u01(rng);
    InputVector u(0.02 * u01(rng), 0.008 * u01(rng));
    DisturbanceVector d(0.01 * u01(rng), 0.01 * u01(rng));
    const Linearization lin = Linearize(p, x, u, d);
    ASSERT_TRUE(lin.ok);
    StateVector f;
    ASSERT_TRUE(EvaluateModel(p, x, u, d, &f));
    EXPECT_LT((lin.f - f).norm(), 1e-14 * (1 + f.norm()));
    for (int j = 0; j < kNx + kNu; ++j) {
      // f is linear in u: a large input step has no truncation error.
      const double h = j < kNx ? 1e-6 * (1 + std::abs(x(j))) : 1e-4;
      StateVector xp = x, xm = x;
      InputVector up = u, um = u;
      if (j < kNx) {
        xp(j) += h;
        xm(j) -= h;
      } else {
        up(j - kNx) += h;
        um(j - kNx) -= h;
      }
      StateVector fp, fm;
      ASSERT_TRUE(EvaluateModel(p, xp, up, d, &fp));
      ASSERT_TRUE(EvaluateModel(p, xm, um, d, &fm));
      const StateVector fd = (fp - fm) / (2 * h);
      const StateVector ad = j < kNx ? StateVector(lin.A.col(j)) : StateVector(lin.B.col(j - kNx));
      for (int r = 0; r < kNx; ++r) {
        EXPECT_NEAR(ad(r), fd(r), 1e-6 * (1 + std::abs(fd(r))))
            << "trial " << trial << " d f" << r << " / d z" << j;
      }
    }
  }
}

// Jet evaluation gives the same value as double evaluation.
TEST(Model, JetValueEqualsDouble) {
  using Jet = ceres::Jet<double, 3>;
  const Parameters p = NominalParameters();
  const Equilibrium eq = ComputeEquilibrium(p, 0.2, 0.1);
  StateVector x = eq.x;
  x(kDAlphaV) = 0.3;
  x(kDAlphaH) = -0.2;
  StateVector f;
  ASSERT_TRUE(EvaluateModel(p, x, eq.u, DisturbanceVector::Zero(), &f));
  Jet xj[kNx], uj[kNu], dj[kNd], fj[kNx];
  for (int i = 0; i < kNx; ++i) xj[i] = Jet(x(i));
  for (int i = 0; i < kNu; ++i) uj[i] = Jet(eq.u(i));
  for (int i = 0; i < kNd; ++i) dj[i] = Jet(0.0);
  ASSERT_TRUE(TrmsModel()(xj, uj, dj, p.Cast<Jet>(), fj));
  for (int i = 0; i < kNx; ++i) EXPECT_NEAR(fj[i].a, f(i), 1e-14 * (1 + std::abs(f(i))));
}

TEST(Model, RejectsNonFiniteState) {
  const Parameters p = NominalParameters();
  StateVector x = StateVector::Zero();
  x(kDAlphaV) = std::nan("");
  StateVector f;
  EXPECT_FALSE(EvaluateModel(p, x, InputVector::Zero(), DisturbanceVector::Zero(), &f));
}

}  // namespace
}  // namespace model_test
}  // namespace trms

#include "trms/simulator.h"

#include <cmath>

#include <cvode/cvode.h>
#include <gtest/gtest.h>

#include "trms/excitation.h"

namespace trms {
namespace simulator_test {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Fixed-step RK4 of the same model on a ZOH input sequence (the independent
// reference: a different integrator, step h = dt / substeps).
std::vector<StateVector> Rk4Reference(const Parameters& p, const StateVector& x0,
                                      const InputSequence& seq, int substeps) {
  std::vector<StateVector> xs{x0};
  StateVector x = x0;
  const double d[kNd] = {0, 0};
  for (size_t k = 0; k + 1 < seq.t.size(); ++k) {
    const double h = (seq.t[k + 1] - seq.t[k]) / substeps;
    for (int s = 0; s < substeps; ++s) {
      EXPECT_TRUE(Rk4Step(TrmsModel(), p, seq.u[k].data(), d, h, x.data()));
    }
    xs.push_back(x);
  }
  return xs;
}

// A main rotor spinning down with the coupling removed: pitch at pi/2 (cos = 0
// decouples the rotor from yaw in M), no thrust (kfv = 0) and no gravity
// moment, so the pivot stays at rest and
//   a7 dw/dt = -ktv w^2 - Bmr w  =>  w(t) = b w0 e^{-bt} / (b + k w0 (1 - e^{-bt}))
// with b = Bmr / a7, k = ktv / a7.
// 20 s of multisine around the Table I hover, 100 Hz: the accuracy tests' input.
InputSequence Multisine20s(const Equilibrium& hover) {
  ExcitationOptions eo;
  eo.duration = 20;
  eo.dt = 0.01;
  eo.seed = 3;
  return MakeExcitation(hover.u, eo);
}

TEST(Simulator, RotorSpinDownMatchesAnalyticSolution) {
  Parameters p = NominalParameters();
  p.kfv = 0;
  p.b1 = 0;
  p.b2 = 0;
  StateVector x0;
  x0 << kPi / 2, p.ah0, 0, 0, 200.0, 0;
  SimulatorOptions opt;
  opt.rtol = 1e-11;
  opt.atol = 1e-12;
  Simulator sim(p, opt);
  sim.Reset(0, x0);
  const double b = p.Bmr / p.a7, k = p.ktv / p.a7, w0 = 200.0;
  double worst = 0;
  for (int i = 1; i <= 100; ++i) {
    const double t = 0.1 * i;
    ASSERT_TRUE(sim.Advance(t, InputVector::Zero(), DisturbanceFn()).ok());
    const double e = std::exp(-b * t);
    const double w = b * w0 * e / (b + k * w0 * (1 - e));
    worst = std::max(worst, std::abs(sim.state()(kOmegaM) - w) / w);
    EXPECT_NEAR(sim.state()(kAlphaV), kPi / 2, 1e-12);
    EXPECT_NEAR(sim.state()(kAlphaH), p.ah0, 1e-12);
  }
  EXPECT_LT(worst, 1e-8);
}

// docs/model.md accuracy target: with rtol 1e-10 the states agree with an
// independent high-accuracy integration to <= 1e-7 over 20 s of excitation.
TEST(Simulator, AgreesWithFineRk4OverTwentySecondsOfMultisine) {
  const Parameters p = NominalParameters();
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  const InputSequence seq = Multisine20s(hover);
  const auto ref = Rk4Reference(p, hover.x, seq, 40);      // h = 2.5e-4 s
  const auto ref2 = Rk4Reference(p, hover.x, seq, 80);     // h = 1.25e-4 s
  SimulatorOptions opt;
  opt.rtol = 1e-10;
  opt.atol = 1e-12;
  const SimulationResult sim = Simulate(p, hover.x, seq.t, seq.u, {}, DisturbanceFn(), opt);
  ASSERT_TRUE(sim.outcome.ok()) << sim.outcome.message;
  ASSERT_EQ(sim.x.size(), seq.t.size());
  double ref_err = 0, worst = 0;
  for (size_t k = 0; k < ref.size(); ++k) {
    ref_err = std::max(ref_err, (ref[k] - ref2[k]).cwiseAbs().maxCoeff());
    worst = std::max(worst, (sim.x[k] - ref2[k]).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(ref_err, 1e-9);  // the reference itself has converged
  // Measured 9.7e-8, on the tail rotor speed (~150 rad/s: 6e-10 relative),
  // with the default Adams method; the angles agree to ~2e-9 rad. BDF at the
  // same rtol reaches only ~2.6e-7, which is why Adams is the default.
  EXPECT_LT(worst, 1e-7);
  std::printf("CVODE rtol 1e-10 vs RK4 reference: worst |error| %.3g\n", worst);
  // The excitation really moved the system.
  double swing = 0;
  for (const auto& x : sim.x) swing = std::max(swing, std::abs(x(kAlphaV)));
  EXPECT_GT(swing, 0.03);
}

// The fixed-point nonlinear solver (no Jacobian, no linear solve; the closed
// loop's choice) is as accurate as Newton at the same tolerances, both at
// rtol 1e-10 and at the closed loop's rtol = atol = 1e-6.
TEST(Simulator, FixedPointIterationAgreesWithFineRk4) {
  const Parameters p = NominalParameters();
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  const InputSequence seq = Multisine20s(hover);
  const auto ref = Rk4Reference(p, hover.x, seq, 80);
  for (const double tol : {1e-10, 1e-6}) {
    SimulatorOptions newton;
    newton.rtol = tol;
    newton.atol = tol < 1e-8 ? 1e-12 : tol;
    const SimulationResult nsim = Simulate(p, hover.x, seq.t, seq.u, {}, DisturbanceFn(), newton);
    ASSERT_TRUE(nsim.outcome.ok());
    double newton_worst = 0;
    for (size_t k = 0; k < ref.size(); ++k) {
      newton_worst = std::max(newton_worst, (nsim.x[k] - ref[k]).cwiseAbs().maxCoeff());
    }
    SimulatorOptions opt = newton;
    opt.nonlinear_solver = SimulatorOptions::NonlinearSolver::kFixedPoint;
    const SimulationResult sim = Simulate(p, hover.x, seq.t, seq.u, {}, DisturbanceFn(), opt);
    ASSERT_TRUE(sim.outcome.ok()) << sim.outcome.message;
    ASSERT_EQ(sim.x.size(), seq.t.size());
    double worst_angle = 0, worst = 0;
    for (size_t k = 0; k < ref.size(); ++k) {
      worst = std::max(worst, (sim.x[k] - ref[k]).cwiseAbs().maxCoeff());
      worst_angle = std::max(worst_angle, (sim.x[k] - ref[k]).head<2>().cwiseAbs().maxCoeff());
    }
    std::printf("rtol %g vs RK4 reference: fixed-point worst |error| %.3g (angles %.3g), Newton %.3g\n",
                tol, worst, worst_angle, newton_worst);
    // Measured: 9.6e-8 (Newton 9.7e-8) at rtol 1e-10; at 1e-6, 1.9e-3 rad/s on
    // a rotor speed (1.3e-5 relative, Newton the same) and 8.5e-5 rad on the
    // angles, the global error of 20 s open loop. Bounds: measured x 1.25.
    EXPECT_LE(worst, 1.1 * newton_worst);
    if (tol < 1e-8) {
      EXPECT_LT(worst, 1e-7);
    } else {
      EXPECT_LT(worst_angle, 1.1e-4);
      EXPECT_LT(worst, 2.4e-3);
    }
  }
}

// The explicit Dormand-Prince 5(4) integrator (the closed loop's default) on
// the same 20 s of multisine against the converged RK4 reference, at the
// closed loop's tolerances (rtol 1e-7, atol 1e-8) and tight ones, beside CVODE
// at the same tolerances.
TEST(Simulator, DormandPrinceAgreesWithFineRk4) {
  const Parameters p = NominalParameters();
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  const InputSequence seq = Multisine20s(hover);
  const auto ref = Rk4Reference(p, hover.x, seq, 80);
  for (const double tol : {1e-7, 1e-10}) {
    SimulatorOptions dp;
    dp.method = SimulatorOptions::Method::kDormandPrince;
    dp.rtol = tol;
    dp.atol = tol < 1e-8 ? 1e-12 : 1e-8;
    SimulatorOptions cvode = dp;
    cvode.method = SimulatorOptions::Method::kAdams;
    double worst[2] = {0, 0}, worst_angle[2] = {0, 0};
    long steps[2] = {0, 0};
    for (int m = 0; m < 2; ++m) {
      Simulator sim(p, m == 0 ? dp : cvode);
      sim.Reset(0, hover.x);
      for (size_t k = 0; k + 1 < seq.t.size(); ++k) {
        ASSERT_TRUE(sim.Advance(seq.t[k + 1], seq.u[k], DisturbanceFn()).ok());
        worst[m] = std::max(worst[m], (sim.state() - ref[k + 1]).cwiseAbs().maxCoeff());
        worst_angle[m] =
            std::max(worst_angle[m], (sim.state() - ref[k + 1]).head<2>().cwiseAbs().maxCoeff());
      }
      steps[m] = sim.total_steps();
    }
    std::printf("rtol %g vs RK4 reference: Dormand-Prince worst |error| %.3g (angles %.3g, %ld steps), "
                "CVODE Adams %.3g (angles %.3g, %ld steps)\n",
                tol, worst[0], worst_angle[0], steps[0], worst[1], worst_angle[1], steps[1]);
    // Measured: rtol 1e-7: 8.0e-10 (angles 2.4e-11 rad) in 2000 steps, one
    // per 10 ms sample (CVODE Adams: 3.4e-4, angles 6.7e-6 rad, 13 840
    // steps); rtol 1e-10: 4.1e-11 in 5405 steps (CVODE 9.7e-8, 29 808 steps).
    // Bounds: measured x 1.25, and never worse on the angles than CVODE at
    // the same tolerances.
    EXPECT_LE(worst_angle[0], worst_angle[1]);
    if (tol < 1e-8) {
      EXPECT_LT(worst[0], 5.1e-11);
    } else {
      EXPECT_LT(worst[0], 1e-9);
      EXPECT_LT(worst_angle[0], 3e-11);
    }
  }
}

// Zero-order hold: a step in u at t_k has no effect before t_k.
TEST(Simulator, ZeroOrderHoldRespected) {
  const Parameters p = NominalParameters();
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  std::vector<double> t;
  std::vector<InputVector> u0, u1;
  for (int k = 0; k <= 100; ++k) {
    t.push_back(0.01 * k);
    u0.push_back(hover.u);
    u1.push_back(k >= 50 ? InputVector(hover.u + InputVector(0.005, 0.002)) : hover.u);
  }
  const SimulationResult a = Simulate(p, hover.x, t, u0, {}, DisturbanceFn());
  const SimulationResult b = Simulate(p, hover.x, t, u1, {}, DisturbanceFn());
  ASSERT_TRUE(a.outcome.ok() && b.outcome.ok());
  for (int k = 0; k <= 50; ++k) EXPECT_EQ(a.x[k], b.x[k]) << "k = " << k;
  EXPECT_GT(b.x[51](kOmegaM) - a.x[51](kOmegaM), 0.5);  // acts within the first interval
}

TEST(Simulator, DisturbanceFunctionActs) {
  const Parameters p = NominalParameters();
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  Simulator sim(p);
  sim.Reset(0, hover.x);
  ASSERT_TRUE(sim.Advance(1.0, hover.u, [](double) { return DisturbanceVector(0.01, 0); }).ok());
  EXPECT_GT(sim.state()(kAlphaV), 0.01);
  Simulator still(p);
  still.Reset(0, hover.x);
  ASSERT_TRUE(still.Advance(1.0, hover.u, DisturbanceFn()).ok());
  EXPECT_LT(still.state().head<4>().cwiseAbs().maxCoeff(), 1e-9);  // hover is an equilibrium
}

TEST(Simulator, CvodeFailureReportedWithTimeAndFlag) {
  const Parameters p = NominalParameters();
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  SimulatorOptions opt;
  opt.max_steps = 3;
  Simulator sim(p, opt);
  sim.Reset(0, hover.x);
  const AdvanceOutcome o = sim.Advance(50.0, hover.u + InputVector(0.01, 0), DisturbanceFn());
  EXPECT_FALSE(o.ok());
  EXPECT_EQ(o.status, SimStatus::kCvodeFailure);
  EXPECT_EQ(o.cvode_flag, CV_TOO_MUCH_WORK);
  EXPECT_GT(o.t, 0.0);
  EXPECT_LT(o.t, 50.0);
  EXPECT_NE(o.message.find("CV_TOO_MUCH_WORK"), std::string::npos) << o.message;
  // The state was not advanced past the failure.
  EXPECT_EQ(sim.time(), 0.0);
}

TEST(Simulator, LeavingTheModelDomainIsReported) {
  Parameters p = NominalParameters();
  // A pitch torque so large the beam flips over the top, where the ground
  // effect term of this parameter set becomes singular (H + lm sin < r_mr / 4).
  p.H = 0.26;
  StateVector x0 = StateVector::Zero();
  x0(kAlphaV) = -0.8;
  x0(kDAlphaV) = -5;
  Simulator sim(p);
  sim.Reset(0, x0);
  const AdvanceOutcome o = sim.Advance(2.0, InputVector::Zero(), DisturbanceFn());
  EXPECT_FALSE(o.ok());
  EXPECT_EQ(o.status, SimStatus::kDiverged) << o.message;
  EXPECT_LT(o.t, 2.0);
}

TEST(Simulator, OptionsValidated) {
  SimulatorOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.rtol = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("rtol"), std::string::npos);
  o = SimulatorOptions();
  o.atol = -1;
  EXPECT_FALSE(o.IsValid(&why));
}

}  // namespace
}  // namespace simulator_test
}  // namespace trms

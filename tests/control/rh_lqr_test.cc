// The adaptive RH-LQR (rh_lqr.h) and the hover-LQR baseline (lqr_hover.h).
#include "trms/rh_lqr.h"

#include <cmath>

#include <Eigen/LU>
#include <gtest/gtest.h>

#include "care_test_util.h"
#include "heap_counter.h"
#include "test_util.h"
#include "trms/closed_loop.h"
#include "trms/lqr_hover.h"
#include "trms/simulator.h"

namespace trms {
namespace rh_lqr_test {
namespace {

using testing::MakeScenario;

// The shipped default with docs/model.md's unfiltered c^ (c_hat_filter = 0)
// and step 4 as the paper writes it (reference_mode: paper), so steps 2-4 can
// be checked against the formulas as written.
ControllerConfig Default() {
  ControllerConfig c = DefaultControllerConfig();
  c.c_hat_filter = 0;
  c.reference_mode = ReferenceMode::kPaper;
  return c;
}

// A, B by central differences of the double model: independent of the Jet
// linearisation the controller uses.
void FiniteDifferenceJacobians(const Parameters& p, const StateVector& x, const InputVector& u,
                               StateMatrix* A, InputMatrix* B) {
  const DisturbanceVector d = DisturbanceVector::Zero();
  for (int j = 0; j < kNx; ++j) {
    const double h = 1e-6 * std::max(1.0, std::abs(x(j)));
    StateVector xp = x, xm = x, fp, fm;
    xp(j) += h;
    xm(j) -= h;
    EvaluateModel(p, xp, u, d, &fp);
    EvaluateModel(p, xm, u, d, &fm);
    A->col(j) = (fp - fm) / (2 * h);
  }
  for (int j = 0; j < kNu; ++j) {
    const double h = 1e-9;
    InputVector up = u, um = u;
    StateVector fp, fm;
    up(j) += h;
    um(j) -= h;
    EvaluateModel(p, x, up, d, &fp);
    EvaluateModel(p, x, um, d, &fm);
    B->col(j) = (fp - fm) / (2 * h);
  }
}

double CareResidual(const StateMatrix& A, const InputMatrix& B, const StateMatrix& Q,
                    const Eigen::Matrix2d& R, const StateMatrix& X) {
  const StateMatrix res = A.transpose() * X + X * A - X * B * R.inverse() * B.transpose() * X + Q;
  return res.norm() / (Q.norm() + 2 * (A.transpose() * X).norm() +
                       (X * B * R.inverse() * B.transpose() * X).norm());
}

// A tracking state near hover, with rates and rotor speeds off-equilibrium.
StateVector NearHover(const Parameters& p) {
  StateVector x = ComputeEquilibrium(p, 0.05, -0.1).x;
  x(kDAlphaV) = 0.02;
  x(kDAlphaH) = -0.03;
  x(kOmegaM) += 2.0;
  x(kOmegaT) -= 3.0;
  return x;
}

TEST(RhLqr, StepsTwoToFourEqualADirectEvaluationOfTheFormulas) {
  const Parameters p = NominalParameters();
  ControllerConfig cfg = Default();
  RhLqr c(cfg, p);
  const StateVector x1 = NearHover(p);
  const OutputVector w0(0.04, -0.08), w1(0.045, -0.085), w2(0.05, -0.09);
  const InputVector u1 = c.Step(0.0, x1, w0, w0);
  // The first sample: c^ = 0, v^ = 0, r = w(0) (no correction: y^ is no measurement).
  EXPECT_TRUE(c.internals().c_hat.isZero(0.0));
  EXPECT_TRUE(c.internals().v_hat.isZero(0.0));
  EXPECT_EQ(c.internals().r, w0);
  EXPECT_TRUE(c.internals().regular);

  // The plant moves for delta under u1; the second sample is checked in full.
  Simulator sim(p);
  sim.Reset(0.0, x1);
  ASSERT_TRUE(sim.Advance(cfg.delta, u1, DisturbanceFn()).ok());
  const StateVector x2 = sim.state();
  const double s_before = c.R_scale();
  const InputVector u2 = c.Step(cfg.delta, x2, w2, w1);
  const RhLqr::Internals& in = c.internals();

  // Step 2 at (x2, u^ = u1).
  StateMatrix A;
  InputMatrix B;
  FiniteDifferenceJacobians(p, x2, u1, &A, &B);
  StateVector f;
  ASSERT_TRUE(EvaluateModel(p, x2, u1, DisturbanceVector::Zero(), &f));
  EXPECT_LE((in.A - A).cwiseAbs().maxCoeff(), 1e-6 * A.cwiseAbs().maxCoeff());
  EXPECT_LE((in.B - B).cwiseAbs().maxCoeff(), 1e-6 * B.cwiseAbs().maxCoeff());
  EXPECT_LE((in.f - f).cwiseAbs().maxCoeff(), 1e-12 * f.cwiseAbs().maxCoeff());
  const StateVector d = f - in.A * x2 - in.B * u1;  // with the exact A, B: d is a cancellation
  EXPECT_LE((in.d - d).cwiseAbs().maxCoeff(), 1e-12 * (in.A * x2).cwiseAbs().maxCoeff());
  const StateVector c_hat = (x2 - x1) / cfg.delta - f;
  EXPECT_LE((in.c_hat - c_hat).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT(c_hat.cwiseAbs().maxCoeff(), 1e-4);  // not trivially zero
  const OutputVector y1 = x1.head<2>();
  EXPECT_TRUE(in.v_hat.isZero(0.0));  // y^ - C x^ with y = C x
  const OutputVector r = w2 + (w1 - y1);
  EXPECT_LE((in.r - r).cwiseAbs().maxCoeff(), 1e-15);

  // Step 3: F = [A B; C 0].
  Eigen::Matrix<double, 8, 8> F = Eigen::Matrix<double, 8, 8>::Zero();
  F.topLeftCorner<6, 6>() = in.A;
  F.topRightCorner<6, 2>() = in.B;
  F(6, 0) = F(7, 1) = 1;
  EXPECT_EQ(in.F, F);

  // Step 4 by an unscaled full-pivoting LU: F (x_s; u_s) = (-d - c^; r - v^).
  Eigen::Matrix<double, 8, 1> rhs;
  rhs << -in.d - c_hat, r;
  const Eigen::Matrix<double, 8, 1> z = F.fullPivLu().solve(rhs);
  EXPECT_LE((in.x_s - z.head<6>()).cwiseAbs().maxCoeff(), 1e-9 * z.cwiseAbs().maxCoeff());
  EXPECT_LE((in.u_s - z.tail<2>()).cwiseAbs().maxCoeff(), 1e-9 * z.cwiseAbs().maxCoeff());
  EXPECT_LE((F * z - rhs).norm(), 1e-9 * rhs.norm());
  EXPECT_NEAR(in.x_s(kAlphaV), r(0), 1e-12);  // C x_s = r - v^
  EXPECT_NEAR(in.x_s(kAlphaH), r(1), 1e-12);

  // Step 5: X solves the CARE with R = s R0, and u = -R^-1 B' X (x - x_s) + u_s.
  const double s = c.last_step().R_scale;
  const Eigen::Matrix2d R = s * cfg.R;
  EXPECT_LE(CareResidual(in.A, in.B, cfg.Q, R, in.X), 1e-9);  // the warm path's tolerance
  const Eigen::Matrix<double, 2, 6> K = R.inverse() * in.B.transpose() * in.X;
  EXPECT_LE((in.K - K).cwiseAbs().maxCoeff(), 1e-8 * K.cwiseAbs().maxCoeff());
  InputVector u = -K * (x2 - in.x_s) + in.u_s;
  EXPECT_LE((c.last_step().u_unsaturated - u).cwiseAbs().maxCoeff(), 1e-10);
  u = u.cwiseMax(cfg.u_min).cwiseMin(cfg.u_max);
  EXPECT_LE((u2 - u).cwiseAbs().maxCoeff(), 1e-10);
  // Step 8: the memory and R := mu R (not below R_min).
  EXPECT_EQ(c.x_hat(), x2);
  EXPECT_EQ(c.u_hat(), u2);
  EXPECT_EQ(c.y_hat(), OutputVector(x2.head<2>()));
  EXPECT_DOUBLE_EQ(c.R_scale(), std::max(cfg.mu * s, cfg.R_min));
  if (c.last_step().rescales == 0) {
    EXPECT_EQ(s, s_before);
  }
}

TEST(RhLqr, GammaLoopRaisesRUntilUIsInsideUOrTheBoundsStopIt) {
  const Parameters p = NominalParameters();
  ControllerConfig cfg = Default();
  cfg.R_min = 1e-3;
  cfg.R_max = 1e3;
  cfg.max_rescale = 30;
  const StateVector xh = ComputeEquilibrium(p, 0, 0).x;
  // A large pitch error: the first design at R0 asks for too much torque.
  const OutputVector w(0.4, 0.0);
  {
    RhLqr c(cfg, p);
    const InputVector u = c.Step(0, xh, w, w);
    const StepInfo& info = c.last_step();
    ASSERT_GT(info.rescales, 0) << "the test needs a first u outside U";
    EXPECT_TRUE(info.events & kEventRescale);
    EXPECT_DOUBLE_EQ(info.R_scale, std::min(std::pow(cfg.gamma, info.rescales), cfg.R_max));
    EXPECT_TRUE((u.array() >= cfg.u_min.array()).all() && (u.array() <= cfg.u_max.array()).all());
    if (!(info.events & kEventSaturated)) {
      EXPECT_EQ(u, info.u_unsaturated);  // the loop found an R with u in U
    }
    EXPECT_EQ(c.counts().rescales, info.rescales);
  }
  {
    // No repetitions allowed: the first u is clipped onto U.
    ControllerConfig c0 = cfg;
    c0.max_rescale = 0;
    RhLqr c(c0, p);
    const InputVector u = c.Step(0, xh, w, w);
    EXPECT_EQ(c.last_step().rescales, 0);
    EXPECT_TRUE(c.last_step().events & kEventSaturated);
    EXPECT_EQ(u, c.last_step().u_unsaturated.cwiseMax(cfg.u_min).cwiseMin(cfg.u_max));
    EXPECT_DOUBLE_EQ(c.R_scale(), cfg.mu);
  }
  {
    // R_max = 1: R cannot grow, so there is no repetition either.
    ControllerConfig c1 = cfg;
    c1.R_max = 1;
    RhLqr c(c1, p);
    c.Step(0, xh, w, w);
    EXPECT_EQ(c.last_step().rescales, 0);
    EXPECT_TRUE(c.last_step().events & kEventSaturated);
  }
}

TEST(RhLqr, RotorsStoppedStartHoldsTheStartupInputUntilFIsRegular) {
  const Parameters p = NominalParameters();
  const ControllerConfig cfg = Default();
  RhLqr c(cfg, p);
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  EXPECT_EQ(c.startup_input(), hover.u);
  const StateVector x0 = StateVector::Zero();
  const OutputVector w = OutputVector::Zero();
  const InputVector u0 = c.Step(0, x0, w, w);
  EXPECT_FALSE(c.internals().regular);
  EXPECT_LT(c.internals().rcond, 1e-15);  // exactly singular up to rounding
  EXPECT_TRUE(c.last_step().events & kEventSingularF);
  EXPECT_TRUE(c.last_step().events & kEventStartup);
  EXPECT_EQ(u0, hover.u);
  EXPECT_EQ(c.counts().singular_f, 1);
  EXPECT_DOUBLE_EQ(c.R_scale(), 1.0);  // a held sample does not shrink R
  EXPECT_EQ(c.x_hat(), x0);            // but the memory is the sample's
  EXPECT_EQ(c.u_hat(), u0);
  // One interval of the start-up torque spins the rotors up; F is regular then.
  Simulator sim(p);
  sim.Reset(0, x0);
  ASSERT_TRUE(sim.Advance(cfg.delta, u0, DisturbanceFn()).ok());
  EXPECT_GT(sim.state()(kOmegaM), 1.0);
  EXPECT_GT(sim.state()(kOmegaT), 1.0);
  c.Step(cfg.delta, sim.state(), w, w);
  EXPECT_TRUE(c.internals().regular) << "rcond " << c.internals().rcond;
  EXPECT_FALSE(c.last_step().events & kEventSingularF);
  EXPECT_GE(c.internals().rcond, cfg.rcond_min);
}

TEST(RhLqr, NonFiniteMeasurementHoldsThePreviousInput) {
  const Parameters p = NominalParameters();
  RhLqr c(Default(), p);
  const StateVector xh = ComputeEquilibrium(p, 0, 0).x;
  const InputVector u1 = c.Step(0, xh, OutputVector::Zero(), OutputVector::Zero());
  StateVector bad = xh;
  bad(kDAlphaH) = std::nan("");
  const InputVector u2 = c.Step(0.01, bad, OutputVector::Zero(), OutputVector::Zero());
  EXPECT_EQ(u2, u1);
  EXPECT_TRUE(c.last_step().events & kEventModelFailure);
  EXPECT_EQ(c.counts().model_failures, 1);
}

TEST(RhLqr, ResetReproducesTheSameRun) {
  const Parameters p = NominalParameters();
  RhLqr c(Default(), p);
  const StateVector x = NearHover(p);
  const OutputVector w(0.1, 0.1);
  const InputVector a1 = c.Step(0, x, w, w);
  const InputVector a2 = c.Step(0.01, x, w, w);
  c.Reset();
  EXPECT_EQ(c.counts().samples, 0);
  EXPECT_EQ(c.Step(0, x, w, w), a1);
  EXPECT_EQ(c.Step(0.01, x, w, w), a2);
}

// A closed loop on a scenario built in code; checks U and R at every sample.
ClosedLoopResult RunChecked(const Scenario& s, Controller& c) {
  const ClosedLoopResult r = RunClosedLoop(s, NominalParameters(), c);
  EXPECT_TRUE(r.ok()) << r.message;
  const ControllerConfig& cfg = c.config();
  for (size_t k = 0; k < r.size(); ++k) {
    for (int i = 0; i < kNu; ++i) {
      EXPECT_GE(r.u[k](i), cfg.u_min(i)) << "t = " << r.t[k];
      EXPECT_LE(r.u[k](i), cfg.u_max(i)) << "t = " << r.t[k];
      if (c.type() == ControllerType::kRhLqr) {
        const double s_k = r.R[k](i) / cfg.R(i, i);
        EXPECT_GE(s_k, cfg.R_min * (1 - 1e-12)) << "t = " << r.t[k];
        EXPECT_LE(s_k, cfg.R_max * (1 + 1e-12)) << "t = " << r.t[k];
      }
    }
    EXPECT_TRUE(r.x[k].allFinite());
  }
  return r;
}

double MaxAbsErrorAfter(const ClosedLoopResult& r, int channel, double t0) {
  double m = 0;
  for (size_t k = 0; k < r.size(); ++k) {
    if (r.t[k] >= t0) m = std::max(m, std::abs(r.w[k](channel) - r.y[k](channel)));
  }
  return m;
}

TEST(RhLqr, HoldsHover) {
  const Parameters p = NominalParameters();
  RhLqr c(Default(), p);
  const Scenario s = MakeScenario("hover", 10, ComputeEquilibrium(p, 0, 0).x);
  const ClosedLoopResult r = RunChecked(s, c);
  std::printf("  hover: max |e| %.3g, %.3g\n", MaxAbsErrorAfter(r, 0, 0), MaxAbsErrorAfter(r, 1, 0));
  // Exactly at hover it stays there up to round-off (measured 9e-18 rad).
  EXPECT_LE(MaxAbsErrorAfter(r, 0, 0), 1e-14);
  EXPECT_LE(MaxAbsErrorAfter(r, 1, 0), 1e-14);
  EXPECT_EQ(r.counts.saturations, 0);
  EXPECT_EQ(r.counts.singular_f, 0);
}

class RhLqrTracksAStep : public ::testing::TestWithParam<int> {};

TEST_P(RhLqrTracksAStep, InEachAxis) {
  const int axis = GetParam();
  const Parameters p = NominalParameters();
  RhLqr c(Default(), p);
  Scenario s = MakeScenario("step", 12, ComputeEquilibrium(p, 0, 0).x);
  s.reference[axis] = Signal({testing::Step(0.1, 1.0)});
  const ClosedLoopResult r = RunChecked(s, c);
  std::printf("  step 0.1 rad on %s: max |e| after 7 s: %.3g (that axis), %.3g (the other); "
              "after 3 s: %.3g\n", axis == 0 ? "alpha_v" : "alpha_h", MaxAbsErrorAfter(r, axis, 7.0),
              MaxAbsErrorAfter(r, 1 - axis, 7.0), MaxAbsErrorAfter(r, axis, 3.0));
  // Two seconds after the step (measured 6.5e-6 rad on alpha_v, 1.9e-4 rad on
  // alpha_h; bounds x 1.25), and from 6 s after it on the error of both axes
  // is zero up to round-off (measured <= 7e-12 and 2.4e-10 rad): r's
  // correction w(t - delta) - y^ and c^ remove every steady-state error.
  EXPECT_LE(MaxAbsErrorAfter(r, axis, 3.0), axis == 0 ? 8.2e-6 : 2.35e-4);
  EXPECT_LE(MaxAbsErrorAfter(r, axis, 7.0), 1e-9);
  EXPECT_LE(MaxAbsErrorAfter(r, 1 - axis, 7.0), 1e-9);
}
INSTANTIATE_TEST_SUITE_P(PitchAndYaw, RhLqrTracksAStep, ::testing::Values(0, 1));

// Step() allocates nothing: replay 20 s of the fig4 loop (the rotors-stopped
// start with its singular F, saturated samples, step-6 repetitions, warm and
// cold CARE solves, a Reset) through a fresh controller and count every heap
// allocation (malloc, operator new, Eigen) while it runs.
TEST(RhLqr, StepAllocatesNothing) {
  if (!testing::HeapCounterAvailable()) GTEST_SKIP() << "heap counter off (sanitizer build)";
  const Parameters p = NominalParameters();
  Scenario s = LoadScenario(testing::SourcePath("data/scenarios/fig4.yaml"));
  s.duration = 20;
  auto recorder = MakeController(Default(), p);
  const ClosedLoopResult r = RunClosedLoop(s, p, *recorder);
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_GT(r.counts.rescales, 0);
  ASSERT_GT(r.counts.saturations, 0);
  // The paper's rh_lqr, the trajectory-aware one (with the reference's
  // derivatives evaluated inside the counted loop, as RunClosedLoop does), the
  // baseline.
  for (int variant = 0; variant < 3; ++variant) {
    const ControllerType type = variant < 2 ? ControllerType::kRhLqr : ControllerType::kLqrHover;
    ControllerConfig cfg = Default();
    cfg.type = type;
    if (variant == 1) {
      cfg.reference_mode = ReferenceMode::kTrajectory;
      cfg.reference_filter = 0.2;
    }
    auto c = MakeController(cfg, p);
    double sink = 0;
    const long before = testing::HeapAllocations();
    for (int pass = 0; pass < 2; ++pass) {
      c->Reset();
      for (size_t k = 0; k < r.size(); ++k) {
        const ReferenceSample ref = s.ReferenceTrajectory(r.t[k], cfg.reference_filter);
        const InputVector u =
            c->Step(r.t[k], r.x_measured[k], r.w[k], r.w[k > 0 ? k - 1 : 0], ref);
        sink += u.sum();
      }
    }
    const long allocations = testing::HeapAllocations() - before;
    EXPECT_EQ(allocations, 0) << ControllerTypeName(type) << " variant " << variant;
    EXPECT_TRUE(std::isfinite(sink));
    if (variant == 0) {
      // The replay went through the same events as the recorded run.
      EXPECT_EQ(c->counts().singular_f, r.counts.singular_f);
      EXPECT_GT(c->counts().rescales, 0);
    }
  }
}

// reference_mode: trajectory. Step 4's target moves with the reference: the
// same F with A x_s + B u_s + d + c^ = (w_dot, w_ddot, 0, 0) (rates from
// w_dot, u_s the feedforward that gives the accelerations w_ddot on the
// linearised model) and C x_s = r with r = w + (w(t - delta) - y^) of ref.w.
// The paper's mode ignores the derivatives.
TEST(RhLqr, TrajectoryTargetFollowsTheReference) {
  const Parameters p = NominalParameters();
  ControllerConfig cfg = Default();
  cfg.reference_mode = ReferenceMode::kTrajectory;
  RhLqr c(cfg, p);
  ControllerConfig paper_cfg = Default();
  RhLqr paper(paper_cfg, p);
  const StateVector x1 = NearHover(p);
  ReferenceSample r0, r1;
  r0.w = OutputVector(0.04, -0.08);
  r0.w_dot = OutputVector(0.06, -0.1);
  r0.w_ddot = OutputVector(-0.02, 0.03);
  r1 = r0;
  r1.w += cfg.delta * r0.w_dot;
  const InputVector u1 = c.Step(0.0, x1, r0.w, r0.w, r0);
  EXPECT_EQ(c.internals().r, r0.w);
  RhLqr paper2(paper_cfg, p);
  const InputVector up = paper.Step(0.0, x1, r0.w, r0.w, r0);
  EXPECT_EQ(up, paper2.Step(0.0, x1, r0.w, r0.w)) << "the paper's mode reads no derivatives";
  EXPECT_GT((u1 - up).norm(), 1e-6) << "the trajectory target differs";
  Simulator sim(p);
  sim.Reset(0.0, x1);
  ASSERT_TRUE(sim.Advance(cfg.delta, u1, DisturbanceFn()).ok());
  const StateVector x2 = sim.state();
  c.Step(cfg.delta, x2, r1.w, r0.w, r1);
  const RhLqr::Internals& in = c.internals();
  ASSERT_TRUE(in.regular);
  EXPECT_LT((in.r - (r1.w + (r0.w - Output(x1)))).norm(), 1e-15);
  StateVector xdot = StateVector::Zero();
  xdot.head<kNy>() = r1.w_dot;
  xdot.segment<kNy>(2) = r1.w_ddot;
  const StateVector residual = in.A * in.x_s + in.B * in.u_s + in.d + in.c_hat - xdot;
  EXPECT_LT(residual.cwiseAbs().maxCoeff(), 1e-9) << residual.transpose();
  EXPECT_LT((Output(in.x_s) - (in.r - in.v_hat)).norm(), 1e-12);
  // The target's rates are the reference's (up to c^'s rows 0, 1: the
  // one-interval difference of the angles minus the rates).
  EXPECT_LT((in.x_s.segment<kNy>(2) - (r1.w_dot - in.c_hat.head<kNy>())).norm(), 1e-12);
  EXPECT_GT(in.x_s.segment<kNy>(2).norm(), 0.05);
}

// ---- the baseline -----------------------------------------------------------

TEST(LqrHover, DesignAtHover) {
  const Parameters p = NominalParameters();
  ControllerConfig cfg = Default();
  cfg.type = ControllerType::kLqrHover;
  LqrHover c(cfg, p);
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  const Linearization lin = Linearize(p, hover.x, hover.u);
  // K = R0^-1 B' X with X the CARE solution at hover (the dynamic-size robust
  // solver, another code path than the controller's fixed-size one).
  const CareResult care = SolveCare(lin.A, lin.B, cfg.Q, cfg.R);
  ASSERT_EQ(care.status, CareStatus::kSuccess) << care.message;
  const StateMatrix X = care.X;
  EXPECT_LE(CareResidual(lin.A, lin.B, cfg.Q, cfg.R, X), 1e-12);
  const Eigen::Matrix<double, 2, 6> K = cfg.R.inverse() * lin.B.transpose() * X;
  EXPECT_LE((c.gain() - K).cwiseAbs().maxCoeff(), 1e-8 * K.cwiseAbs().maxCoeff());
  const Eigen::VectorXcd eig = testing::Eigenvalues(lin.A - lin.B * c.gain());
  for (int i = 0; i < eig.size(); ++i) EXPECT_LT(eig(i).real(), 0);
  // At hover with w = 0: u is the hover input.
  const InputVector u = c.Step(0, hover.x, OutputVector::Zero(), OutputVector::Zero());
  EXPECT_LE((u - hover.u).cwiseAbs().maxCoeff(), 1e-15);
  // The feed-forward is the steady state of the linear model: A dx + B du = 0, C dx = dw.
  const OutputVector dw(0.1, -0.2);
  const StateVector dx = c.Nx() * dw;
  const InputVector du = c.Nu() * dw;
  EXPECT_LE((lin.A * dx + lin.B * du).norm(), 1e-10);
  EXPECT_LE((dx.head<2>() - dw).norm(), 1e-14);
  // u = u_s - K (x - x_s), clipped.
  const StateVector x = NearHover(p);
  const InputVector ux = c.Step(0.01, x, dw, dw);
  const InputVector expect = (hover.u + du - c.gain() * (x - (hover.x + dx)))
                                 .cwiseMax(cfg.u_min)
                                 .cwiseMin(cfg.u_max);
  EXPECT_LE((ux - expect).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(LqrHover, HoldsHoverAndSaturates) {
  const Parameters p = NominalParameters();
  ControllerConfig cfg = Default();
  cfg.type = ControllerType::kLqrHover;
  auto c = MakeController(cfg, p);
  EXPECT_EQ(c->type(), ControllerType::kLqrHover);
  const Scenario s = MakeScenario("hover", 5, ComputeEquilibrium(p, 0, 0).x);
  const ClosedLoopResult r = RunChecked(s, *c);
  std::printf("  lqr_hover at hover: max |e| %.3g, %.3g\n", MaxAbsErrorAfter(r, 0, 0),
              MaxAbsErrorAfter(r, 1, 0));
  EXPECT_LE(MaxAbsErrorAfter(r, 0, 0), 1e-14);  // measured 3.4e-17 rad
  EXPECT_LE(MaxAbsErrorAfter(r, 1, 0), 1e-14);
  // From the rotors stopped the demanded torque is beyond U: clipped.
  const InputVector u = c->Step(0, StateVector::Zero(), OutputVector::Zero(), OutputVector::Zero());
  EXPECT_TRUE(c->last_step().events & kEventSaturated);
  EXPECT_EQ(u(kTauM), cfg.u_max(kTauM));
}

TEST(Controller, FactoryAndEventNames) {
  const Parameters p = NominalParameters();
  EXPECT_EQ(MakeController(Default(), p)->type(), ControllerType::kRhLqr);
  EXPECT_STREQ(MakeController(Default(), p)->name(), "rh_lqr");
  EXPECT_EQ(FormatEvents(0, 0), "");
  EXPECT_EQ(FormatEvents(kEventRescale | kEventSaturated, 3), "rescale:3|saturated");
  EXPECT_EQ(FormatEvents(kEventSingularF | kEventStartup, 0), "singular_f|startup");
  ControllerConfig bad = Default();
  bad.mu = 2;
  EXPECT_THROW(MakeController(bad, p), InputError);
}

}  // namespace
}  // namespace rh_lqr_test
}  // namespace trms

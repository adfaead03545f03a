// The closed-loop experiment design (trms/closed_loop_excitation.h) on the
// open-loop-unstable rig of tests/identify/closed_loop_log.h.
#include "trms/closed_loop_excitation.h"

#include <algorithm>
#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "../identify/closed_loop_log.h"
#include "trms/errors.h"

namespace trms {
namespace closed_loop_excitation_test {
namespace {

using ::testing::HasSubstr;
using testing::ClosedLoopLog;
using testing::kHoverPitch;
using testing::UnstableRig;

// ClosedLoopLog's LQR weights and the excitation's input box, as a controller file.
ControllerConfig RigController(const Parameters& p) {
  ControllerConfig c = DefaultControllerConfig();
  c.type = ControllerType::kLqrHover;
  c.Q = StateMatrix::Zero();
  c.Q.diagonal() << 1, 0.01, 0.1, 0.001, 1e-6, 1e-6;
  c.R = Eigen::Matrix2d::Identity() * 100;
  const ExcitationOptions eo = DefaultExcitation(p);
  c.u_min = InputVector(eo.u_min[0], eo.u_min[1]);
  c.u_max = InputVector(eo.u_max[0], eo.u_max[1]);
  return c;
}

// ClosedLoopLog's dither: `type` with amplitudes of 0.006 N m around the hover input.
InputSequence RigExcitation(const Parameters& p, const InputVector& u_hover, ExcitationType type,
                            uint64_t seed, double duration, double amplitude = 0.006) {
  ExcitationOptions eo = DefaultExcitation(p);
  eo.type = type;
  eo.duration = duration;
  eo.seed = seed;
  eo.amplitude_m = amplitude;
  eo.amplitude_t = amplitude;
  return MakeExcitation(u_hover, eo);
}

ClosedLoopExcitationOptions AtPitch(double alpha_v) {
  ClosedLoopExcitationOptions o;
  o.alpha_v = alpha_v;
  o.simulator.rtol = 1e-9;
  o.simulator.atol = 1e-11;
  return o;
}

TEST(ClosedLoopExcitation, KeepsTheUnstableRigStableWhereTheOpenLoopReplayDiverges) {
  const Parameters p = UnstableRig();
  const ControllerConfig c = RigController(p);
  const HoverLqrDesign lqr = DesignHoverLqr(p, c, kHoverPitch, 0);
  const InputSequence exc = RigExcitation(p, lqr.u_hover, ExcitationType::kPrbs, 1, 5.0);
  const auto r =
      SimulateClosedLoopExcitation(p, c, DitherOf(exc, lqr.u_hover), AtPitch(kHoverPitch));
  EXPECT_FALSE(r.diverged) << r.divergence << " at " << r.diverged_at;
  EXPECT_EQ(r.samples, exc.t.size());
  EXPECT_LT(r.max_deviation, 0.15);  // measured 0.102 rad (the open loop: > 0.5 rad)
  for (const InputVector& u : r.inputs.u) {
    for (int j = 0; j < kNu; ++j) {
      EXPECT_GE(u(j), c.u_min(j));
      EXPECT_LE(u(j), c.u_max(j));
    }
  }
  // The same dither around the same hover input, open loop, leaves the hover.
  const SimulationResult open = Simulate(p, lqr.x_hover, exc.t, exc.u, {}, DisturbanceFn());
  double worst = 0;
  for (const StateVector& x : open.x) worst = std::max(worst, std::abs(x(kAlphaV) - kHoverPitch));
  EXPECT_GT(worst, 0.5) << "the open-loop replay stayed within " << worst << " rad";
}

TEST(ClosedLoopExcitation, IsTheTestHelpersClosedLoopExperiment) {
  // ClosedLoopLog (no noise) runs the same loop by hand: same inputs, same log.
  const Parameters p = UnstableRig();
  const ControllerConfig c = RigController(p);
  const HoverLqrDesign lqr = DesignHoverLqr(p, c, kHoverPitch, 0);
  const InputSequence exc = RigExcitation(p, lqr.u_hover, ExcitationType::kMultisine, 2, 3.0);
  const auto r =
      SimulateClosedLoopExcitation(p, c, DitherOf(exc, lqr.u_hover), AtPitch(kHoverPitch));
  const Log ref = ClosedLoopLog(p, ExcitationType::kMultisine, 2, 3.0, 0.0,
                                "alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t");
  ASSERT_EQ(r.log.size(), ref.size());
  for (size_t k = 0; k < ref.size(); ++k) {
    ASSERT_EQ(r.log.t[k], ref.t[k]);
    EXPECT_LT((r.log.u[k] - ref.u[k]).cwiseAbs().maxCoeff(), 1e-9) << "k = " << k;
    EXPECT_LT((r.log.x[k] - ref.x[k]).cwiseAbs().maxCoeff(), 1e-6) << "k = " << k;
  }
}

TEST(ClosedLoopExcitation, TheInputsReplayedOpenLoopGiveTheExpectedLog) {
  // Without noise the log is the plant's response to the inputs: an open-loop
  // replay reproduces it until the unstable plant amplifies the integration
  // error (compared over 1 s).
  const Parameters p = UnstableRig();
  const ControllerConfig c = RigController(p);
  const HoverLqrDesign lqr = DesignHoverLqr(p, c, kHoverPitch, 0);
  const InputSequence exc = RigExcitation(p, lqr.u_hover, ExcitationType::kChirp, 3, 1.0);
  const auto r =
      SimulateClosedLoopExcitation(p, c, DitherOf(exc, lqr.u_hover), AtPitch(kHoverPitch));
  SimulatorOptions so;
  so.rtol = 1e-9;
  so.atol = 1e-11;
  const SimulationResult replay =
      Simulate(p, lqr.x_hover, r.inputs.t, r.inputs.u, {}, DisturbanceFn(), so);
  ASSERT_TRUE(replay.outcome.ok()) << replay.outcome.message;
  ASSERT_EQ(replay.x.size(), r.log.size());
  double worst = 0;
  for (size_t k = 0; k < replay.x.size(); ++k) {
    worst = std::max(worst, (replay.x[k] - r.log.x[k]).head<4>().cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-7);
}

TEST(ClosedLoopExcitation, CountsTheSamplesOnABound) {
  // A dither of 0.02 N m against a tail box of +-0.01 N m saturates.
  const Parameters p = UnstableRig();
  const ControllerConfig c = RigController(p);
  const HoverLqrDesign lqr = DesignHoverLqr(p, c, kHoverPitch, 0);
  const InputSequence exc = RigExcitation(p, lqr.u_hover, ExcitationType::kPrbs, 4, 3.0, 0.02);
  const auto r =
      SimulateClosedLoopExcitation(p, c, DitherOf(exc, lqr.u_hover), AtPitch(kHoverPitch));
  size_t on_bound[2] = {0, 0}, either = 0;
  for (const InputVector& u : r.inputs.u) {
    bool any = false;
    for (int j = 0; j < kNu; ++j) {
      ASSERT_GE(u(j), c.u_min(j));
      ASSERT_LE(u(j), c.u_max(j));
      const bool at = u(j) == c.u_min(j) || u(j) == c.u_max(j);
      on_bound[j] += at;
      any = any || at;
    }
    either += any;
  }
  EXPECT_GT(r.samples_on_bound, 0u);
  EXPECT_EQ(r.on_bound[0], on_bound[0]);
  EXPECT_EQ(r.on_bound[1], on_bound[1]);
  EXPECT_EQ(r.samples_on_bound, either);
  EXPECT_DOUBLE_EQ(r.saturation_share, static_cast<double>(either) / r.samples);
}

TEST(ClosedLoopExcitation, AVoltageRigLogsVolts) {
  const Parameters p = testing::WithActuator(UnstableRig(), 0.018, 0.0036);
  ControllerConfig c = RigController(p);  // DefaultExcitation(p): the box in volts
  c.R(0, 0) *= p.kum * p.kum;
  c.R(1, 1) *= p.kut * p.kut;
  const HoverLqrDesign lqr = DesignHoverLqr(p, c, kHoverPitch, 0);
  const InputSequence exc =
      RigExcitation(p, lqr.u_hover, ExcitationType::kPrbs, 1, 3.0, 0.006 / p.kum);
  const auto r =
      SimulateClosedLoopExcitation(p, c, DitherOf(exc, lqr.u_hover), AtPitch(kHoverPitch));
  EXPECT_FALSE(r.diverged) << r.divergence;
  EXPECT_EQ(r.inputs.input, InputKind::kVoltage);
  EXPECT_EQ(r.log.input, InputKind::kVoltage);
  EXPECT_LT(r.max_deviation, 0.1);
}

TEST(ClosedLoopExcitation, TheShippedUnstableRigIsTheTestsRig) {
  // data/params/unstable_example.yaml and data/controllers/unstable_lqr.yaml
  // (the README's command) are UnstableRig() and RigController().
  const Parameters shipped = LoadParameters(testing::SourcePath("data/params/unstable_example.yaml"));
  const Parameters rig = UnstableRig();
  for (int i = 0; i < kNumParameters; ++i) EXPECT_EQ(shipped[i], rig[i]) << ParameterTable()[i].name;
  const ControllerConfig c = LoadControllerConfig(testing::SourcePath("data/controllers/unstable_lqr.yaml"));
  const ControllerConfig want = RigController(rig);
  EXPECT_EQ(c.type, ControllerType::kLqrHover);
  EXPECT_EQ(c.delta, want.delta);
  EXPECT_EQ(c.Q, want.Q);
  EXPECT_EQ(c.R, want.R);
  EXPECT_EQ(c.u_min, want.u_min);
  EXPECT_EQ(c.u_max, want.u_max);
}

TEST(ClosedLoopExcitation, BadInputsAreErrorsNamingTheField) {
  const Parameters p = UnstableRig();
  const ControllerConfig c = RigController(p);
  const HoverLqrDesign lqr = DesignHoverLqr(p, c, kHoverPitch, 0);
  const InputSequence exc = RigExcitation(p, lqr.u_hover, ExcitationType::kPrbs, 1, 1.0);
  const InputSequence dither = DitherOf(exc, lqr.u_hover);
  ControllerConfig slow = c;
  slow.delta = 0.02;
  auto message = [&](const ControllerConfig& config, const InputSequence& d,
                     const ClosedLoopExcitationOptions& o) {
    try {
      SimulateClosedLoopExcitation(p, config, d, o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message(slow, dither, AtPitch(kHoverPitch)), HasSubstr("`dt` 0.01"));
  ClosedLoopExcitationOptions noisy = AtPitch(kHoverPitch);
  noisy.noise_sigma = -1;
  EXPECT_THAT(message(c, dither, noisy), HasSubstr("`noise_sigma` -1"));
  // The hover input at a pitch of 1.5 rad is outside the +-0.03 N m box.
  EXPECT_THAT(message(c, dither, AtPitch(1.5)), HasSubstr("`hover` 1.5,0"));
  InputSequence one = dither;
  one.t.resize(1);
  one.u.resize(1);
  EXPECT_THAT(message(c, one, AtPitch(kHoverPitch)), HasSubstr("at least 2 samples"));
}

}  // namespace
}  // namespace closed_loop_excitation_test
}  // namespace trms

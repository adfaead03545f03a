// The closed loop (closed_loop.h) on the paper's scenarios, both controllers.
#include "trms/closed_loop.h"

#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>

#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/rh_lqr.h"
#include "trms/tracking_validation.h"

namespace trms {
namespace closed_loop_test {
namespace {

using testing::SourcePath;
using testing::TempDir;

Scenario Load(const std::string& name) { return LoadScenario(SourcePath("data/scenarios/" + name + ".yaml")); }

// The shipped default with docs/model.md's unfiltered c^ and static target
// (reference_mode: paper): the paper's algorithm exactly; the regression
// values below were measured so.
ControllerConfig Config(ControllerType type) {
  ControllerConfig c = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  c.type = type;
  c.c_hat_filter = 0;
  c.reference_mode = ReferenceMode::kPaper;
  return c;
}

// Whether a run's verdict holds with every metric scaled by up to 1 +- tol:
// it passes with each metric below bound / (1 + tol), or fails with one
// above bound / (1 - tol) (or without a finite value: a failed run).
bool VerdictHolds(const Scenario& s, const RunSummary& r, double tol) {
  bool all_well_below = true;
  for (const Threshold& t : s.thresholds) {
    const std::optional<double> v = MetricValue(r, t.metric, t.channel);
    if (!v || !std::isfinite(*v) || *v * (1 - tol) > t.bound) return true;
    if (*v * (1 + tol) > t.bound) all_well_below = false;
  }
  return all_well_below;
}

double RmseAfter(const ClosedLoopResult& r, int channel, double t0) {
  double sum = 0;
  long n = 0;
  for (size_t k = 0; k < r.size(); ++k) {
    if (r.t[k] < t0) continue;
    const double e = r.w[k](channel) - r.y[k](channel);
    sum += e * e;
    ++n;
  }
  return std::sqrt(sum / static_cast<double>(n));
}

// Every sample finite and within U; the run complete.
void CheckRun(const ClosedLoopResult& r, const ControllerConfig& cfg, double duration) {
  ASSERT_TRUE(r.ok()) << r.message;
  ASSERT_EQ(r.size(), static_cast<size_t>(std::llround(duration / cfg.delta)) + 1);
  EXPECT_DOUBLE_EQ(r.t.back(), duration);
  long outside = 0, non_finite = 0;
  for (size_t k = 0; k < r.size(); ++k) {
    for (int i = 0; i < kNu; ++i) {
      if (r.u[k](i) < cfg.u_min(i) || r.u[k](i) > cfg.u_max(i)) ++outside;
    }
    if (!r.x[k].allFinite() || !r.u[k].allFinite() || !r.R[k].allFinite() || !r.w[k].allFinite() ||
        !r.d[k].allFinite()) {
      ++non_finite;
    }
  }
  EXPECT_EQ(outside, 0);
  EXPECT_EQ(non_finite, 0);
}

struct Case {
  const char* scenario;
  ControllerType type;
  // Regression bounds: the RMSE after the transient measured on this model
  // (see the comment at each value) times 1.25.
  double rmse_alpha_v, rmse_alpha_h;
  double last10_alpha_v, last10_alpha_h;  // the same over the last 10 s
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.scenario << "/" << ControllerTypeName(c.type);
}

class ClosedLoopPaperScenario : public ::testing::TestWithParam<Case> {};

TEST_P(ClosedLoopPaperScenario, FromRotorsStoppedWithinUNoNanEndsTracking) {
  const Case& c = GetParam();
  const Scenario s = Load(c.scenario);
  const ControllerConfig cfg = Config(c.type);
  auto ctrl = MakeController(cfg, NominalParameters());
  const ClosedLoopResult r = RunClosedLoop(s, NominalParameters(), *ctrl);
  CheckRun(r, cfg, s.duration);
  const double ev = RmseAfter(r, 0, s.transient), eh = RmseAfter(r, 1, s.transient);
  RecordProperty("rmse_after_transient_alpha_v", std::to_string(ev));
  RecordProperty("rmse_after_transient_alpha_h", std::to_string(eh));
  std::printf("  %s/%s: rmse after %g s: alpha_v %.6g rad, alpha_h %.6g rad (last 10 s: %.6g, "
              "%.6g); saturated %ld, rescales %ld, singular F %ld, CARE fallbacks %ld\n",
              c.scenario, ControllerTypeName(c.type), s.transient, ev, eh,
              RmseAfter(r, 0, s.duration - 10), RmseAfter(r, 1, s.duration - 10),
              r.counts.saturations, r.counts.rescales, r.counts.singular_f, r.counts.care_fallbacks);
  EXPECT_LE(ev, c.rmse_alpha_v);
  EXPECT_LE(eh, c.rmse_alpha_h);
  // Ends tracking: the RMSE over the last 10 s.
  EXPECT_LE(RmseAfter(r, 0, s.duration - 10), c.last10_alpha_v);
  EXPECT_LE(RmseAfter(r, 1, s.duration - 10), c.last10_alpha_h);
  if (c.type == ControllerType::kRhLqr) {
    // The rotors-stopped start is a singular F (held, then regular).
    EXPECT_GE(r.counts.singular_f, 1);
    EXPECT_TRUE(r.events[0] & kEventSingularF);
    EXPECT_EQ(r.counts.care_failures, 0);
  }
}

// Measured RMSE [rad] after the 10 s transient and over the last 10 s
// (Release, Table I model, the closed loop's default integrator); the bounds
// are measured x 1.25:
//                   after transient        last 10 s
//                   alpha_v   alpha_h      alpha_v   alpha_h
//   fig4 rh_lqr     0.011612  0.024403     0.013468  0.015004
//   fig5 rh_lqr     0.012535  0.023240     0.013452  0.015256
//   fig4 lqr_hover  0.024384  0.036041     0.016472  0.021541
//   fig5 lqr_hover  0.024333  0.037069     0.016327  0.018130
// The margin is not loose: near rotor-speed zero crossings the loop amplifies
// round-off-level differences (two rtol 1e-10 integrations, Newton vs
// fixed-point, differ by up to 0.07 rad for ~1 s on fig4 and their alpha_h
// RMSEs by 7.5 %), so a compiler or libm change can move these by several %.
constexpr double kMargin = 1.25;
INSTANTIATE_TEST_SUITE_P(
    Fig4AndFig5, ClosedLoopPaperScenario,
    ::testing::Values(
        Case{"fig4", ControllerType::kRhLqr, 0.011612 * kMargin, 0.024403 * kMargin,
             0.013468 * kMargin, 0.015004 * kMargin},
        Case{"fig5", ControllerType::kRhLqr, 0.012535 * kMargin, 0.023240 * kMargin,
             0.013452 * kMargin, 0.015256 * kMargin},
        Case{"fig4", ControllerType::kLqrHover, 0.024384 * kMargin, 0.036041 * kMargin,
             0.016472 * kMargin, 0.021541 * kMargin},
        Case{"fig5", ControllerType::kLqrHover, 0.024333 * kMargin, 0.037069 * kMargin,
             0.016327 * kMargin, 0.018130 * kMargin}));

// Measurement noise (data/scenarios/noise.yaml: fig4 with 1 mrad on the
// angles): docs/model.md's c^ divides it by delta; the c_hat_filter extension
// (0.1 s, the shipped default) restores the noise-free tracking. Measured
// RMSE after the transient [rad]: unfiltered 0.03852 / 0.05428, filtered
// 0.01240 / 0.02269 (alpha_v / alpha_h); bounds: measured x 1.25.
TEST(ClosedLoop, FilteredCHatTracksUnderMeasurementNoise) {
  const Scenario s = Load("noise");
  ControllerConfig raw = Config(ControllerType::kRhLqr);
  ControllerConfig filtered = raw;
  filtered.c_hat_filter = 0.1;
  auto a = MakeController(raw, NominalParameters());
  auto b = MakeController(filtered, NominalParameters());
  const ClosedLoopResult ra = RunClosedLoop(s, NominalParameters(), *a);
  const ClosedLoopResult rb = RunClosedLoop(s, NominalParameters(), *b);
  CheckRun(ra, raw, s.duration);
  CheckRun(rb, filtered, s.duration);
  const double av = RmseAfter(ra, 0, s.transient), ah = RmseAfter(ra, 1, s.transient);
  const double bv = RmseAfter(rb, 0, s.transient), bh = RmseAfter(rb, 1, s.transient);
  std::printf("  noise: rmse after transient unfiltered %.5g / %.5g, filtered %.5g / %.5g rad\n",
              av, ah, bv, bh);
  EXPECT_LE(bv, 0.01240 * kMargin);
  EXPECT_LE(bh, 0.02269 * kMargin);
  EXPECT_LT(2 * bv, av);  // the filter is what makes the difference
  EXPECT_LT(1.5 * bh, ah);
}

// The trajectory-aware target (reference_mode: trajectory, the shipped
// default) against the paper's static target, same weights: issue 13's goals
// as requirements (fig4, fig5 RMSE after the transient <= 0.004 / 0.008 rad)
// and at least twice better than the paper's mode on each axis on the sine
// references; on rest_start's steps no worse than the hover-LQR baseline.
// Measured on the Table I model [rad], trajectory / paper: fig4 0.0017 /
// 0.0116 (alpha_v), 0.0011 / 0.0243 (alpha_h); fig5 0.0029 / 0.0126,
// 0.0020 / 0.0234; fast_reference 0.0041 / 0.0293, 0.0028 / 0.0673.
TEST(ClosedLoop, TrajectoryTargetRemovesTheLag) {
  const ControllerConfig shipped = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  ASSERT_EQ(shipped.reference_mode, ReferenceMode::kTrajectory);
  ControllerConfig paper = shipped;
  paper.reference_mode = ReferenceMode::kPaper;
  ControllerConfig hover = shipped;
  hover.type = ControllerType::kLqrHover;
  for (const char* name : {"fig4", "fig5", "fast_reference", "rest_start"}) {
    const Scenario s = Load(name);
    auto a = MakeController(shipped, NominalParameters());
    auto b = MakeController(paper, NominalParameters());
    auto c = MakeController(hover, NominalParameters());
    const ClosedLoopResult ra = RunClosedLoop(s, NominalParameters(), *a);
    const ClosedLoopResult rb = RunClosedLoop(s, NominalParameters(), *b);
    const ClosedLoopResult rc = RunClosedLoop(s, NominalParameters(), *c);
    CheckRun(ra, shipped, s.duration);
    CheckRun(rb, paper, s.duration);
    CheckRun(rc, hover, s.duration);
    for (int ch = 0; ch < 2; ++ch) {
      const double t = RmseAfter(ra, ch, s.transient), p = RmseAfter(rb, ch, s.transient);
      const double h = RmseAfter(rc, ch, s.transient);
      std::printf("  %s ch %d: trajectory %.5g, paper %.5g, hover %.5g rad\n", name, ch, t, p, h);
      EXPECT_LE(t, h) << name << " channel " << ch;
      if (std::string(name) == "rest_start") continue;
      EXPECT_LT(2 * t, p) << name << " channel " << ch;
      if (std::string(name) != "fast_reference") {
        EXPECT_LE(t, ch == 0 ? 0.004 : 0.008) << name;
      }
    }
  }
}

TEST(ClosedLoop, DefaultToleranceAgreesWithTightIntegration) {
  const Scenario s = Load("fig5");
  const ControllerConfig cfg = Config(ControllerType::kRhLqr);
  auto ctrl = MakeController(cfg, NominalParameters());
  const ClosedLoopResult a = RunClosedLoop(s, NominalParameters(), *ctrl);
  ClosedLoopOptions tight;
  tight.simulator = ClosedLoopOptions::HighAccuracySimulatorOptions();
  const ClosedLoopResult b = RunClosedLoop(s, NominalParameters(), *ctrl, tight);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a.size(), b.size());
  double dy = 0;
  for (size_t k = 0; k < a.size() && a.t[k] < 10; ++k) {
    dy = std::max(dy, (a.y[k] - b.y[k]).cwiseAbs().maxCoeff());
  }
  // Measured 1.8e-5 rad (in the first second of the start-up).
  EXPECT_LE(dy, 2.5e-5);
  for (int ch = 0; ch < 2; ++ch) {
    const double ra = RmseAfter(a, ch, s.transient), rb = RmseAfter(b, ch, s.transient);
    // Measured 0.05 %; bounded by the chaotic sensitivity, not the tolerance.
    EXPECT_LE(std::abs(ra - rb), 0.1 * rb) << "channel " << ch;
  }
}

// The closed loop's default integrator (Dormand-Prince 5(4), rtol 1e-7)
// against the high-accuracy reference (CVODE Adams-Newton, rtol 1e-10) on
// every shipped scenario, both controllers as shipped (default.yaml, whose
// rh_lqr runs the trajectory-aware target) and rh_lqr in the paper's mode:
// the same status and verdict, and the metrics the verdicts use.
TEST(ClosedLoop, ExplicitIntegratorMatchesCvodeOnEveryShippedScenario) {
  ControllerConfig cfg = LoadControllerConfig(SourcePath("data/controllers/default.yaml"));
  const ReferenceMode shipped_mode = cfg.reference_mode;
  double worst_spread = 0, worst_trajectory = 0;
  int paper_verdicts_within_sensitivity = 0;
  for (const char* name : {"fig4", "fig5", "fast_reference", "mismatch15", "noise", "rest_start"}) {
    const Scenario s = Load(name);
    const Parameters plant = s.PlantFrom(s.plant ? *s.plant : NominalParameters());
    for (int variant = 0; variant < 3; ++variant) {
      const ControllerType type = variant < 2 ? ControllerType::kRhLqr : ControllerType::kLqrHover;
      const bool paper = variant == 1;
      cfg.type = type;
      cfg.reference_mode = paper ? ReferenceMode::kPaper : shipped_mode;
      auto ctrl = MakeController(cfg, NominalParameters());
      const ClosedLoopResult fast = RunClosedLoop(s, plant, *ctrl);
      ClosedLoopOptions accurate;
      accurate.simulator = ClosedLoopOptions::HighAccuracySimulatorOptions();
      const ClosedLoopResult ref = RunClosedLoop(s, plant, *ctrl, accurate);
      // The loop's own sensitivity: two CVODE runs at rtol 1e-10 that differ
      // only in the nonlinear solver.
      ClosedLoopOptions accurate2 = accurate;
      accurate2.simulator.nonlinear_solver = SimulatorOptions::NonlinearSolver::kFixedPoint;
      const ClosedLoopResult ref2 = RunClosedLoop(s, plant, *ctrl, accurate2);
      const RunSummary a = SummarizeRun(s, cfg, fast), b = SummarizeRun(s, cfg, ref);
      const RunSummary c = SummarizeRun(s, cfg, ref2);
      ASSERT_EQ(fast.status, ref.status) << name << ": " << fast.message << " / " << ref.message;
      // The paper mode's metrics differ by up to 15 % between integrators
      // (below), as between two reference runs: where the reference's verdict
      // would change within that (VerdictHolds), it is the loop's chaotic
      // sensitivity that decides, not the integrator (measured: fast_reference's
      // rmse_after_transient.alpha_h 0.0707 against 0.07 in the sanitizer
      // build, both reference runs below it). Everywhere else, and always for
      // the shipped mode and the baseline, the verdicts must agree.
      if (paper && !VerdictHolds(s, b, 0.15)) {
        ++paper_verdicts_within_sensitivity;
      } else {
        EXPECT_EQ(a.passed, b.passed) << name << " variant " << variant;
      }
      double dy = 0;
      for (size_t k = 0; k < std::min(fast.size(), ref.size()); ++k) {
        dy = std::max(dy, (fast.y[k] - ref.y[k]).cwiseAbs().maxCoeff());
      }
      for (int ch = 0; ch < 2; ++ch) {
        const double ra = a.metrics.after_transient.channels[ch].rmse;
        const double rb = b.metrics.after_transient.channels[ch].rmse;
        const double rc = c.metrics.after_transient.channels[ch].rmse;
        const double rel = std::abs(ra - rb) / rb, spread = std::abs(rc - rb) / rb;
        if (paper) worst_spread = std::max(worst_spread, spread);
        if (type == ControllerType::kRhLqr && !paper) worst_trajectory = std::max(worst_trajectory, rel);
        if (type == ControllerType::kLqrHover) {
          // Measured <= 2.6e-7 relative, max |dy| <= 1.1e-6 rad.
          EXPECT_LE(rel, 1e-4) << name << " channel " << ch;
          EXPECT_LE(dy, 1e-5) << name;
        } else {
          // The adaptive loop amplifies any difference near rotor-speed zero
          // crossings (step 6's discrete rescales): on fig4, fig5,
          // fast_reference and mismatch15 two CVODE runs at rtol 1e-10 that
          // differ only in the nonlinear solver disagree by 0.02-11 %, and
          // Dormand-Prince differs from the reference by the same order
          // (measured 0.05-10 %). On noise and rest_start, where no such
          // crossing is near, both differences are below 1.3e-6. The
          // integrator's own error is what the lqr_hover rows above and
          // simulator_test.cc measure; here the verdicts must agree.
          EXPECT_LE(rel, 0.15) << name << " channel " << ch;
          // The trajectory-aware target keeps the loop away from those
          // crossings' discrete switching: measured <= 6.6e-7 relative.
          if (!paper) {
            EXPECT_LE(rel, 1e-4) << name << " channel " << ch << " (trajectory)";
          }
        }
      }
    }
  }
  // The paper mode's sensitivity is real (not an artefact of one integrator).
  EXPECT_GT(worst_spread, 1e-3);
  std::printf("  worst relative RMSE difference, trajectory mode: %.3g; paper-mode spread %.3g; "
              "paper-mode verdicts within 15 %% of changing (not compared): %d of 6\n",
              worst_trajectory, worst_spread, paper_verdicts_within_sensitivity);
}

TEST(ClosedLoop, NoiseIsSeededAndReachesOnlyTheController) {
  Scenario s = Load("fig4");
  s.duration = 5;
  s.transient = 0;
  s.noise.enabled = true;
  s.noise.sigma << 1e-3, 1e-3, 1e-2, 1e-2, 0.1, 0.1;
  s.noise.seed = 3;
  auto ctrl = MakeController(Config(ControllerType::kRhLqr), NominalParameters());
  const ClosedLoopResult a = RunClosedLoop(s, NominalParameters(), *ctrl);
  const ClosedLoopResult b = RunClosedLoop(s, NominalParameters(), *ctrl);
  s.noise.seed = 4;
  const ClosedLoopResult c = RunClosedLoop(s, NominalParameters(), *ctrl);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok()) << a.message << b.message << c.message;
  EXPECT_EQ(a.u, b.u);
  EXPECT_NE(a.u, c.u);
  // The measurement differs from the plant state by the noise.
  double sum = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    const double e = a.x_measured[k](kAlphaV) - a.x[k](kAlphaV);
    sum += e * e;
  }
  EXPECT_NEAR(std::sqrt(sum / static_cast<double>(a.size())), 1e-3, 1e-4);
}

TEST(ClosedLoop, DivergenceAndSimulationFailureAreStatusesWithTheirCause) {
  const Scenario s = Load("fig4");
  auto ctrl = MakeController(Config(ControllerType::kRhLqr), NominalParameters());
  ClosedLoopOptions o;
  o.max_abs_alpha_v = 0.05;  // the reference reaches 0.2 rad
  const ClosedLoopResult r = RunClosedLoop(s, NominalParameters(), *ctrl, o);
  EXPECT_EQ(r.status, ClosedLoopStatus::kDiverged);
  EXPECT_GT(r.failure_time, 0);
  EXPECT_NE(r.message.find("|alpha_v|"), std::string::npos) << r.message;
  ASSERT_FALSE(r.t.empty());
  EXPECT_LT(r.t.back(), r.failure_time);
  for (const auto& x : r.x) EXPECT_LE(std::abs(x(kAlphaV)), 0.05);

  ClosedLoopOptions starved;
  starved.simulator.max_steps = 1;
  const ClosedLoopResult f = RunClosedLoop(s, NominalParameters(), *ctrl, starved);
  EXPECT_EQ(f.status, ClosedLoopStatus::kSimulationFailure);
  EXPECT_NE(f.message.find("more than 1 steps"), std::string::npos) << f.message;
  EXPECT_STREQ(ClosedLoopStatusName(f.status), "simulation_failure");
  starved.simulator = ClosedLoopOptions::HighAccuracySimulatorOptions();
  starved.simulator.max_steps = 1;
  const ClosedLoopResult g = RunClosedLoop(s, NominalParameters(), *ctrl, starved);
  EXPECT_EQ(g.status, ClosedLoopStatus::kSimulationFailure);
  EXPECT_NE(g.message.find("CVODE failed"), std::string::npos) << g.message;
}

TEST(ClosedLoop, PlantMismatchChangesThePlantOnly) {
  Scenario s = Load("fig4");
  s.duration = 5;
  Parameters plant = NominalParameters();
  plant.kfv *= 1.15;
  auto ctrl = MakeController(Config(ControllerType::kRhLqr), NominalParameters());
  const ClosedLoopResult nominal = RunClosedLoop(s, NominalParameters(), *ctrl);
  const ClosedLoopResult mismatch = RunClosedLoop(s, plant, *ctrl);
  ASSERT_TRUE(nominal.ok() && mismatch.ok());
  EXPECT_EQ(nominal.u[0], mismatch.u[0]);  // same controller, same first sample
  EXPECT_NE(nominal.x.back(), mismatch.x.back());
}

TEST(ClosedLoop, TracesCsvHasTheDocumentedColumns) {
  Scenario s = Load("fig5");
  s.duration = 0.5;
  auto ctrl = MakeController(Config(ControllerType::kRhLqr), NominalParameters());
  const ClosedLoopResult r = RunClosedLoop(s, NominalParameters(), *ctrl);
  ASSERT_TRUE(r.ok());
  TempDir dir;
  const std::string path = dir.File("traces.csv");
  WriteTraces(path, r);
  std::ifstream in(path);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header,
            "t,w_alpha_v,w_alpha_h,alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t,tau_m,tau_t,"
            "d_v,d_h,R_1,R_2,events");
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), r.size());
  // Row 0: the rotors-stopped start, held on a singular F.
  EXPECT_NE(rows[0].find(",singular_f|startup"), std::string::npos) << rows[0];
  std::stringstream ss(rows[1]);
  std::string field;
  std::vector<std::string> fields;
  while (std::getline(ss, field, ',')) fields.push_back(field);
  ASSERT_GE(fields.size(), 15u);
  EXPECT_DOUBLE_EQ(std::stod(fields[0]), r.t[1]);
  EXPECT_DOUBLE_EQ(std::stod(fields[9]), r.u[1](0));
  EXPECT_DOUBLE_EQ(std::stod(fields[13]), r.R[1](0));
}

}  // namespace
}  // namespace closed_loop_test
}  // namespace trms

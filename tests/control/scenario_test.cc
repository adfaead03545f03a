#include "trms/scenario.h"

#include <cmath>

#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/excitation.h"

namespace trms {
namespace scenario_test {
namespace {

using testing::InputErrorOf;
using testing::TempDir;

constexpr double kPi = 3.14159265358979323846;

std::string Minimal(const std::string& extra = "", const std::string& x0 = "[0, 0, 0, 0, 0, 0]") {
  return "name: s1\n"
         "duration: 20\n"
         "x0: " + x0 + "\n"
         "reference:\n"
         "  alpha_v: [{type: sine, amplitude: 0.2, period: 20}]\n"
         "  alpha_h: 0.1\n"
         "disturbance:\n"
         "  d_v: []\n"
         "  d_h: 0\n"
         "transient: 5\n" + extra;
}

TEST(Scenario, ShippedFig4MatchesModelMd) {
  const Scenario s = LoadScenario(testing::SourcePath("data/scenarios/fig4.yaml"));
  EXPECT_EQ(s.name, "fig4");
  EXPECT_EQ(s.duration, 60);
  EXPECT_EQ(s.x0_kind, InitialStateKind::kExplicit);
  EXPECT_TRUE(s.x0.isZero(0.0));
  EXPECT_FALSE(s.plant.has_value());
  EXPECT_FALSE(s.noise.enabled);
  for (double t : {0.0, 1.3, 7.7, 21.0, 59.99}) {
    EXPECT_NEAR(s.Reference(t)(0), 0.2 * std::sin(2 * kPi * t / 20), 1e-15);
    EXPECT_NEAR(s.Reference(t)(1), 0.5 * std::sin(2 * kPi * t / 30), 1e-15);
    EXPECT_NEAR(s.Disturbance(t)(0), 0.004 * std::sin(2 * kPi * t / 7), 1e-15);
    EXPECT_NEAR(s.Disturbance(t)(1), 0.002 * std::sin(2 * kPi * t / 11 + 1), 1e-15);
  }
}

TEST(Scenario, ShippedFig5MatchesModelMd) {
  const Scenario s = LoadScenario(testing::SourcePath("data/scenarios/fig5.yaml"));
  EXPECT_EQ(s.name, "fig5");
  struct Case { double t, d_v, d_h; };
  for (const Case& c : {Case{0, 0, 0}, Case{14.99, 0, 0}, Case{15, 0.01, 0}, Case{16.99, 0.01, 0},
                        Case{17, 0, 0}, Case{25, 0, 0.005}, Case{27, 0, 0}, Case{40, -0.01, 0},
                        Case{41.5, -0.01, 0}, Case{42, 0, 0}, Case{50, 0, -0.005},
                        Case{51.99, 0, -0.005}, Case{52, 0, 0}}) {
    EXPECT_EQ(s.Disturbance(c.t)(0), c.d_v) << "t = " << c.t;
    EXPECT_EQ(s.Disturbance(c.t)(1), c.d_h) << "t = " << c.t;
  }
  EXPECT_NEAR(s.Reference(5)(0), 0.2, 1e-15);
}

TEST(Scenario, EveryTermType) {
  TempDir dir;
  dir.Write("table.csv", "t,value\n0,1\n1,3\n3,-1\n");
  const std::string path = dir.Write(
      "s.yaml",
      "name: terms\nduration: 10\nx0: hover\ntransient: 0\n"
      "reference:\n"
      "  alpha_v:\n"
      "    - {type: constant, value: 0.1}\n"
      "    - {type: step, amplitude: 0.05, time: 2}\n"
      "    - {type: sine, amplitude: 0.2, period: 4, phase: 0.5, offset: 0.01}\n"
      "  alpha_h:\n"
      "    - {type: square, amplitude: 0.3, period: 4, phase: 1.5707963267948966, offset: -0.1}\n"
      "    - {type: pulse, amplitude: 1, start: 1, width: 0.5}\n"
      "disturbance:\n"
      "  d_v: [{type: csv, file: table.csv}]\n"
      "  d_h: [{type: csv, file: table.csv, interpolation: zoh}]\n");
  const Scenario s = LoadScenario(path);
  EXPECT_EQ(s.x0_kind, InitialStateKind::kHover);
  auto av = [](double t) {
    return 0.1 + (t >= 2 ? 0.05 : 0.0) + 0.01 + 0.2 * std::sin(2 * kPi * t / 4 + 0.5);
  };
  for (double t : {0.0, 1.0, 1.999, 2.0, 3.3}) EXPECT_NEAR(s.Reference(t)(0), av(t), 1e-15) << t;
  // Square with phase pi/2 is a quarter period ahead: +0.3 on [0, 1), -0.3 on
  // [1, 3), +0.3 on [3, 5); plus the pulse on [1, 1.5).
  EXPECT_NEAR(s.Reference(0.5)(1), 0.2, 1e-15);
  EXPECT_NEAR(s.Reference(1.0)(1), -0.4 + 1, 1e-15);
  EXPECT_NEAR(s.Reference(1.49)(1), -0.4 + 1, 1e-15);
  EXPECT_NEAR(s.Reference(1.5)(1), -0.4, 1e-15);
  EXPECT_NEAR(s.Reference(2.9)(1), -0.4, 1e-15);
  EXPECT_NEAR(s.Reference(3.1)(1), 0.2, 1e-15);
  // csv: linear and zoh, held before the first and after the last row.
  EXPECT_DOUBLE_EQ(s.Disturbance(-1)(0), 1);
  EXPECT_DOUBLE_EQ(s.Disturbance(0.5)(0), 2);
  EXPECT_DOUBLE_EQ(s.Disturbance(2)(0), 1);
  EXPECT_DOUBLE_EQ(s.Disturbance(9)(0), -1);
  EXPECT_DOUBLE_EQ(s.Disturbance(0.5)(1), 1);
  EXPECT_DOUBLE_EQ(s.Disturbance(1)(1), 3);
  EXPECT_DOUBLE_EQ(s.Disturbance(2.99)(1), 3);
  EXPECT_DOUBLE_EQ(s.Disturbance(3)(1), -1);
  // x0 from the plant.
  const Parameters p = NominalParameters();
  EXPECT_NEAR(s.InitialState(p)(kOmegaM), 119.58, 0.01);
}

// Signal::Eval: analytic derivatives of sines, the closed-form prefilter of
// jumps (signal.h), checked against central differences of the value and
// against the filter's defining ODE tau^2 y'' + 2 tau y' + y = raw.
TEST(Signal, EvalDerivatives) {
  SignalTerm sine;
  sine.type = SignalTermType::kSine;
  sine.amplitude = 0.5;
  sine.period = 30;
  sine.phase = 0.3;
  sine.offset = 0.1;
  SignalTerm square;
  square.type = SignalTermType::kSquare;
  square.amplitude = 0.2;
  square.period = 4;
  square.phase = 1.0;
  SignalTerm pulse;
  pulse.type = SignalTermType::kPulse;
  pulse.amplitude = -0.3;
  pulse.start = 5;
  pulse.width = 2;
  SignalTerm zoh;
  zoh.type = SignalTermType::kCsv;
  zoh.linear = false;
  zoh.table_t = {0, 1.5, 3.2};
  zoh.table_v = {0.0, 0.4, -0.1};
  SignalTerm lin = zoh;
  lin.linear = true;
  const double tau = 0.2, h = 1e-5;
  for (const SignalTerm& term : {sine, testing::Step(0.3, 2.0), square, pulse, zoh}) {
    double o[3], op[3], om[3];
    for (double t : {0.5, 2.05, 2.4, 3.0, 5.3, 6.1, 7.7, 9.0}) {
      term.Eval(t, tau, o);
      term.Eval(t + h, tau, op);
      term.Eval(t - h, tau, om);
      // Away from a jump (none within h of these t).
      EXPECT_NEAR(o[1], (op[0] - om[0]) / (2 * h), 1e-6) << SignalTermTypeName(term.type) << " t " << t;
      EXPECT_NEAR(o[2], (op[1] - om[1]) / (2 * h), 1e-4) << SignalTermTypeName(term.type) << " t " << t;
      if (term.type != SignalTermType::kSine) {
        EXPECT_NEAR(tau * tau * o[2] + 2 * tau * o[1] + o[0], term(t), 1e-12)
            << SignalTermTypeName(term.type) << " t " << t;
      }
    }
  }
  // The prefilter is continuous at a jump and settles on the raw value.
  double o[3];
  testing::Step(0.3, 2.0).Eval(2.0, tau, o);
  EXPECT_NEAR(o[0], 0.0, 1e-15);
  EXPECT_NEAR(o[1], 0.0, 1e-15);
  EXPECT_NEAR(o[2], 0.3 / (tau * tau), 1e-12);
  testing::Step(0.3, 2.0).Eval(2.0 + 50 * tau, tau, o);
  EXPECT_EQ(o[0], 0.3);
  EXPECT_EQ(o[1], 0.0);
  // tau = 0: the raw value, no derivatives; a jump at t <= 0 has settled.
  testing::Step(0.3, 2.0).Eval(2.1, 0, o);
  EXPECT_EQ(o[0], 0.3);
  EXPECT_EQ(o[1], 0.0);
  testing::Step(0.3, 0.0).Eval(0.05, tau, o);
  EXPECT_EQ(o[0], 0.3);
  // A linear table: the segment's slope.
  lin.Eval(2.0, tau, o);
  EXPECT_NEAR(o[0], 0.4 - 0.5 * (0.5 / 1.7), 1e-15);
  EXPECT_NEAR(o[1], -0.5 / 1.7, 1e-15);
  EXPECT_EQ(o[2], 0.0);
  lin.Eval(4.0, tau, o);
  EXPECT_EQ(o[1], 0.0);
  // Scenario::ReferenceTrajectory sums the terms per channel.
  Scenario s = testing::MakeScenario("d", 10, StateVector::Zero());
  s.reference[0] = Signal({sine});
  s.reference[1] = Signal({testing::Step(0.3, 2.0), pulse});
  const ReferenceSample r = s.ReferenceTrajectory(5.5, tau);
  double a[3], b[3], c[3];
  sine.Eval(5.5, tau, a);
  testing::Step(0.3, 2.0).Eval(5.5, tau, b);
  pulse.Eval(5.5, tau, c);
  EXPECT_EQ(r.w(0), a[0]);
  EXPECT_EQ(r.w_dot(0), a[1]);
  EXPECT_EQ(r.w_ddot(0), a[2]);
  EXPECT_EQ(r.w(1), b[0] + c[0]);
  EXPECT_EQ(r.w_dot(1), b[1] + c[1]);
  EXPECT_EQ(r.w_ddot(1), b[2] + c[2]);
}

TEST(Scenario, OptionalNoisePlantThresholds) {
  TempDir dir;
  SaveParameters(dir.File("plant.yaml"), NominalParameters());
  const Scenario s = LoadScenario(dir.Write(
      "s.yaml", Minimal("noise: {sigma: 0.002, seed: 7}\nplant: plant.yaml\n"
                        "thresholds:\n  rmse_after_transient: {alpha_v: 0.05, alpha_h: 0.1}\n"
                        "  max_abs_error_after_transient: {alpha_v: 0.2}\n",
                        "rest")));
  EXPECT_TRUE(s.noise.enabled);
  EXPECT_EQ(s.noise.seed, 7u);
  for (int i = 0; i < kNx; ++i) EXPECT_DOUBLE_EQ(s.noise.sigma(i), 0.002 * NoiseScale(i));
  ASSERT_TRUE(s.plant.has_value());
  EXPECT_EQ(s.plant_path, dir.File("plant.yaml"));
  EXPECT_EQ(s.plant->a1, NominalParameters().a1);
  ASSERT_EQ(s.thresholds.size(), 3u);
  EXPECT_EQ(s.thresholds[0].metric, "rmse_after_transient");
  EXPECT_EQ(s.thresholds[0].channel, "alpha_v");
  EXPECT_EQ(s.thresholds[0].bound, 0.05);
  EXPECT_EQ(s.thresholds[1].channel, "alpha_h");
  EXPECT_EQ(s.thresholds[2].metric, "max_abs_error_after_transient");
  EXPECT_NE(s.thresholds[2].where.find("s.yaml:15"), std::string::npos) << s.thresholds[2].where;
  EXPECT_EQ(s.x0_kind, InitialStateKind::kRest);
  EXPECT_NEAR(s.InitialState(NominalParameters())(kAlphaV), -0.18720, 1e-5);

  const Scenario v = LoadScenario(dir.Write("v.yaml", Minimal("noise: {sigma: [1, 2, 3, 4, 5, 6]}\n")));
  EXPECT_EQ(v.noise.sigma, (StateVector() << 1, 2, 3, 4, 5, 6).finished());
  EXPECT_EQ(v.noise.seed, 1u);
  const Scenario z = LoadScenario(dir.Write("z.yaml", Minimal("noise: {sigma: 0}\n")));
  EXPECT_FALSE(z.noise.enabled);
}

struct Rejection {
  std::string text;
  std::string expected;
};

void PrintTo(const Rejection& r, std::ostream* os) { *os << "'" << r.expected << "'"; }

class ScenarioRejects : public ::testing::TestWithParam<Rejection> {};

TEST_P(ScenarioRejects, WithFileLineAndKey) {
  TempDir dir;
  dir.Write("bad_header.csv", "time,value\n0,1\n");
  dir.Write("bad_value.csv", "t,value\n0,1\n1,abc\n");
  dir.Write("bad_order.csv", "t,value\n0,1\n1,2\n1,3\n");
  dir.Write("ragged.csv", "t,value\n0,1,2\n");
  dir.Write("empty.csv", "t,value\n");
  dir.Write("broken_plant.yaml", "a1: 1\n");
  const std::string path = dir.Write("s.yaml", GetParam().text);
  const std::string msg = InputErrorOf([&] { LoadScenario(path); });
  EXPECT_NE(msg.find(GetParam().expected), std::string::npos) << "message: " << msg;
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t i = s.find(from);
  if (i == std::string::npos) return "REPLACE FAILED: " + from;
  return s.replace(i, from.size(), to);
}

INSTANTIATE_TEST_SUITE_P(
    All, ScenarioRejects,
    ::testing::Values(
        Rejection{Minimal("speed: 3\n"), "s.yaml:11: scenario: unknown key 'speed'"},
        Rejection{Replace(Minimal(), "transient: 5\n", ""), "s.yaml:1: scenario: missing keys: transient"},
        Rejection{Replace(Minimal(), "name: s1", "name: a/b"), "s.yaml:1: name = 'a/b': use letters"},
        Rejection{Replace(Minimal(), "duration: 20", "duration: -1"), "s.yaml:2: duration = -1: must be > 0"},
        Rejection{Replace(Minimal(), "duration: 20", "duration: long"), "s.yaml:2: duration = 'long': not a number"},
        Rejection{Replace(Minimal(), "transient: 5", "transient: 20"), "s.yaml:10: transient = 20: must be in [0, duration = 20)"},
        Rejection{Minimal("", "[0, 0, 0]"), "s.yaml:3: x0 = a list of 3: expected 6 numbers"},
        Rejection{Minimal("", "upright"), "s.yaml:3: x0 = 'upright': expected 6 numbers"},
        Rejection{Minimal("", "[2, 0, 0, 0, 0, 0]"), "s.yaml:3: x0 alpha_v = 2: must be in (-pi/2, pi/2)"},
        Rejection{Minimal("", "[0, 0, q, 0, 0, 0]"), "s.yaml:3: x0[2] = 'q': not a number"},
        Rejection{Replace(Minimal(), "  alpha_h: 0.1\n", ""), "s.yaml:5: reference: missing keys: alpha_h"},
        Rejection{Replace(Minimal(), "  alpha_h: 0.1\n", "  alpha_h: 0.1\n  alpha_x: 0\n"), "s.yaml:7: reference: unknown key 'alpha_x'"},
        Rejection{Replace(Minimal(), "d_h: 0", "d_h: {type: sine}"), "s.yaml:9: disturbance.d_h: expected a list of signal terms or a number"},
        Rejection{Replace(Minimal(), "type: sine,", "type: cosine,"), "s.yaml:5: reference.alpha_v[0].type = 'cosine': unknown signal term (allowed: constant, step, sine, square, pulse, csv)"},
        Rejection{Replace(Minimal(), "period: 20}", "period: 0}"), "s.yaml:5: reference.alpha_v[0].period = 0: must be > 0"},
        Rejection{Replace(Minimal(), "period: 20}", "period: 20, freq: 1}"), "s.yaml:5: reference.alpha_v[0] (sine): unknown key 'freq'"},
        Rejection{Replace(Minimal(), ", period: 20}", "}"), "s.yaml:5: reference.alpha_v[0] (sine): missing keys: period"},
        Rejection{Replace(Minimal(), "amplitude: 0.2", "amplitude: big"), "s.yaml:5: reference.alpha_v[0].amplitude = 'big': not a number"},
        Rejection{Replace(Minimal(), "[{type: sine, amplitude: 0.2, period: 20}]", "[3]"), "s.yaml:5: reference.alpha_v[0]: expected a map with a 'type'"},
        Rejection{Replace(Minimal(), "d_v: []", "d_v: [{type: pulse, amplitude: 1, start: 1, width: -2}]"), "s.yaml:8: disturbance.d_v[0].width = -2: must be > 0"},
        Rejection{Replace(Minimal(), "d_v: []", "d_v: [{type: step, amplitude: 1}]"), "disturbance.d_v[0] (step): missing keys: time"},
        Rejection{Replace(Minimal(), "d_v: []", "d_v: [{type: constant}]"), "disturbance.d_v[0] (constant): missing keys: value"},
        Rejection{Replace(Minimal(), "d_v: []", "d_v: [{type: csv, file: missing.csv}]"), "s.yaml:8: disturbance.d_v[0].file: "},
        Rejection{Replace(Minimal(), "d_v: []", "d_v: [{type: csv, file: missing.csv}]"), "missing.csv: cannot open"},
        Rejection{Replace(Minimal(), "d_v: []", "d_v: [{type: csv, file: bad_header.csv}]"), "bad_header.csv:1: expected the header 't,value', got 'time,value'"},
        Rejection{Replace(Minimal(), "d_v: []", "d_v: [{type: csv, file: bad_value.csv}]"), "bad_value.csv:3: value = 'abc': not a number"},
        Rejection{Replace(Minimal(), "d_v: []", "d_v: [{type: csv, file: bad_order.csv}]"), "bad_order.csv:4: t = 1: times must increase strictly"},
        Rejection{Replace(Minimal(), "d_v: []", "d_v: [{type: csv, file: ragged.csv}]"), "ragged.csv:2: expected 2 fields (t,value), got 3"},
        Rejection{Replace(Minimal(), "d_v: []", "d_v: [{type: csv, file: empty.csv}]"), "empty.csv: no data rows after the header"},
        Rejection{Replace(Minimal(), "d_v: []", "d_v: [{type: csv, file: bad_order.csv, interpolation: cubic}]"), "s.yaml:8: disturbance.d_v[0].interpolation = 'cubic': expected linear or zoh"},
        Rejection{Minimal("noise: {sigma: -1}\n"), "s.yaml:11: noise.sigma: must be >= 0"},
        Rejection{Minimal("noise: {sigma: [1, 2]}\n"), "s.yaml:11: noise.sigma: expected a number or 6 numbers, got 2"},
        Rejection{Minimal("noise: {seed: 3}\n"), "s.yaml:11: noise: missing keys: sigma"},
        Rejection{Minimal("noise: {sigma: 0.1, seed: 1.5}\n"), "s.yaml:11: noise.seed = 1.5: must be a non-negative integer"},
        Rejection{Minimal("plant: broken_plant.yaml\n"), "s.yaml:11: plant: "},
        Rejection{Minimal("plant: broken_plant.yaml\n"), "broken_plant.yaml: missing keys: a2"},
        Rejection{Minimal("thresholds: {rmse: 0.1}\n"), "s.yaml:11: thresholds.rmse: expected a map channel -> bound"},
        Rejection{Minimal("thresholds: {rmse: {alpha_v: low}}\n"), "s.yaml:11: thresholds.rmse.alpha_v = 'low': not a number"},
        Rejection{Minimal("thresholds: [1]\n"), "s.yaml:11: thresholds: expected a map"}));

}  // namespace
}  // namespace scenario_test
}  // namespace trms

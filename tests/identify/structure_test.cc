// Tests of the model's optional structure (issue 12, parts 1 and 2): the
// voltage input with its actuator gains kum, kut, and the asymmetric
// propellers' negative-speed coefficients, in parameter files, the model,
// logs and the fit; and the bad input around them.
#include <algorithm>
#include <cmath>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_util.h"
#include "trms/errors.h"
#include "trms/excitation.h"
#include "trms/experiment.h"
#include "trms/fit.h"
#include "trms/io.h"
#include "trms/log.h"
#include "trms/model.h"
#include "trms/parameters.h"

namespace trms {
namespace structure_test {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using trms::testing::SourcePath;
using trms::testing::TempDir;

std::string Table1Path() { return SourcePath("data/params/table1.yaml"); }
std::string VoltagePath() { return SourcePath("data/params/voltage_example.yaml"); }

// Expects `fn` to throw InputError with every substring of `parts`.
template <typename Fn>
void ExpectInputError(Fn fn, const std::vector<std::string>& parts) {
  try {
    fn();
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    for (const auto& part : parts) EXPECT_THAT(e.what(), HasSubstr(part));
  }
}

std::string Table1Text() { return trms::ReadFile(Table1Path()); }

// ---------------------------------------------------------------------------
// Parameter files

TEST(ModelStructure, TorqueSymmetricIsTheDefault) {
  const Parameters p = LoadParameters(Table1Path());
  EXPECT_EQ(p.structure, ModelStructure());
  EXPECT_EQ(p.structure.input, InputKind::kTorque);
  EXPECT_FALSE(p.structure.Asymmetric());
  for (int i = kFirstStructural; i < kNumParameters; ++i) EXPECT_FALSE(p.structure.IsActive(i));
  // Written back, a torque symmetric file has exactly Table I's keys.
  TempDir dir;
  SaveParameters(dir.File("p.yaml"), p);
  const std::string text = trms::ReadFile(dir.File("p.yaml"));
  EXPECT_THAT(text, Not(HasSubstr("input")));
  EXPECT_THAT(text, Not(HasSubstr("kum")));
  EXPECT_THAT(text, Not(HasSubstr("_neg")));
  const std::string shipped = Table1Text();
  EXPECT_EQ(text, shipped.substr(shipped.find("# TRMS parameters")));
}

TEST(ModelStructure, ShippedVoltageExample) {
  const Parameters v = LoadParameters(VoltagePath());
  const Parameters t = LoadParameters(Table1Path());
  EXPECT_EQ(v.structure.input, InputKind::kVoltage);
  EXPECT_FALSE(v.structure.Asymmetric());
  EXPECT_EQ(v.kum, 0.015);
  EXPECT_EQ(v.kut, 0.004);
  for (int i = 0; i < kFirstStructural; ++i) EXPECT_EQ(v[i], t[i]) << ParameterTable()[i].name;
  // Hover in volts: Table I's hover torques through the actuator, inside
  // data/controllers/voltage.yaml's box (2 V main, 2.5 V tail).
  const Equilibrium hv = ComputeEquilibrium(v, 0, 0);
  const Equilibrium ht = ComputeEquilibrium(t, 0, 0);
  ASSERT_TRUE(hv.converged && ht.converged);
  EXPECT_NEAR(hv.u(0) * v.kum, ht.u(0), 1e-12);
  EXPECT_NEAR(hv.u(1) * v.kut, ht.u(1), 1e-12);
  EXPECT_NEAR(hv.u(0), 0.7063, 1e-4);
  EXPECT_NEAR(hv.u(1), 0.9350, 1e-4);
  EXPECT_LT((hv.x - ht.x).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ModelStructure, SaveLoadRoundTripKeepsTheStructure) {
  TempDir dir;
  Parameters p = LoadParameters(VoltagePath());
  p.kum = 0.0171234567890123;
  p.structure.negative[kKfhNeg - kKfvNeg] = true;
  p.structure.negative[kKthNeg - kKfvNeg] = true;
  p.kfh_neg = 1.3e-6;
  p.kth_neg = 3.1e-8;
  SaveParameters(dir.File("p.yaml"), p);
  const Parameters q = LoadParameters(dir.File("p.yaml"));
  EXPECT_EQ(q.structure, p.structure);
  for (int i = 0; i < kNumParameters; ++i) {
    if (p.structure.IsActive(i)) {
      EXPECT_EQ(p[i], q[i]) << ParameterTable()[i].name;
    }
  }
  const std::string text = trms::ReadFile(dir.File("p.yaml"));
  EXPECT_THAT(text, HasSubstr("input: voltage"));
  EXPECT_THAT(text, HasSubstr("kfh_neg: 1.3e-06"));
  EXPECT_THAT(text, Not(HasSubstr("kfv_neg")));
}

TEST(ModelStructure, ANegativeKeyActivatesItsBranchOnly) {
  TempDir dir;
  const Parameters p = LoadParameters(dir.Write("p.yaml", Table1Text() + "kfh_neg: 1.5e-6\n"));
  EXPECT_EQ(p.structure.input, InputKind::kTorque);
  for (int i = kKfvNeg; i < kNumParameters; ++i) {
    EXPECT_EQ(p.structure.IsActive(i), i == kKfhNeg) << ParameterTable()[i].name;
  }
  EXPECT_EQ(p.kfh_neg, 1.5e-6);
  EXPECT_EQ(PositivePartner(kKfhNeg), kKfh);
  EXPECT_EQ(PositivePartner(kKttNeg), kKtt);
}

TEST(ModelStructure, BadParameterFiles) {
  TempDir dir;
  // kum in a torque file.
  const std::string a = dir.Write("a.yaml", Table1Text() + "kum: 0.015\n");
  ExpectInputError([&] { LoadParameters(a); }, {a, "kum", "input: voltage", "input: torque"});
  // input: voltage without the gains.
  const std::string b = dir.Write("b.yaml", "input: voltage\n" + Table1Text());
  ExpectInputError([&] { LoadParameters(b); }, {b, "missing keys: kum, kut", "actuator gains"});
  // An unknown input kind.
  const std::string c = dir.Write("c.yaml", "input: volts\n" + Table1Text());
  ExpectInputError([&] { LoadParameters(c); }, {c + ":1", "input = 'volts'", "torque", "voltage"});
  const std::string d = dir.Write("d.yaml", "input: [voltage]\n" + Table1Text());
  ExpectInputError([&] { LoadParameters(d); }, {d, "input", "not a scalar"});
  // Duplicate `input`, out-of-domain gain and negative coefficient.
  const std::string e = dir.Write("e.yaml", "input: torque\ninput: voltage\n" + Table1Text());
  ExpectInputError([&] { LoadParameters(e); }, {e, "duplicate key 'input'"});
  const std::string f =
      dir.Write("f.yaml", "input: voltage\n" + Table1Text() + "kum: -0.01\nkut: 0.004\n");
  ExpectInputError([&] { LoadParameters(f); }, {f, "kum = -0.01", "must be > 0", "N m/V"});
  const std::string g = dir.Write("g.yaml", Table1Text() + "kfh_neg: 0\n");
  ExpectInputError([&] { LoadParameters(g); }, {g, "kfh_neg = 0", "must be > 0"});
  // The key order does not matter: `input` may come last.
  const Parameters late = LoadParameters(
      dir.Write("h.yaml", Table1Text() + "kum: 0.015\nkut: 0.004\ninput: voltage\n"));
  EXPECT_EQ(late.structure.input, InputKind::kVoltage);
}

// ---------------------------------------------------------------------------
// The model

StateVector RandomState(std::mt19937_64* rng, double w_lo) {
  std::uniform_real_distribution<double> ang(-0.8, 0.8), rate(-1.5, 1.5), w(w_lo, 200.0);
  StateVector x;
  x << ang(*rng), ang(*rng), rate(*rng), rate(*rng), w(*rng), w(*rng);
  return x;
}

TEST(ModelStructure, VoltageModelIsTheTorqueModelThroughTheActuator) {
  const Parameters v = LoadParameters(VoltagePath());
  const Parameters t = LoadParameters(Table1Path());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> volts(-2.0, 2.0);
  for (int n = 0; n < 50; ++n) {
    const StateVector x = RandomState(&rng, -150.0);
    const InputVector u(volts(rng), volts(rng));
    const InputVector tau(v.kum * u(0), v.kut * u(1));
    const DisturbanceVector d(0.003, -0.001);
    StateVector fv, ft;
    ASSERT_TRUE(EvaluateModel(v, x, u, d, &fv));
    ASSERT_TRUE(EvaluateModel(t, x, tau, d, &ft));
    EXPECT_EQ(fv, ft);  // the same arithmetic: bit-identical
    // B = df/du carries the gains; A is the torque model's.
    const Linearization lv = Linearize(v, x, u, d);
    const Linearization lt = Linearize(t, x, tau, d);
    ASSERT_TRUE(lv.ok && lt.ok);
    EXPECT_EQ(lv.A, lt.A);
    for (int r = 0; r < kNx; ++r) {
      EXPECT_NEAR(lv.B(r, 0), v.kum * lt.B(r, 0), 1e-12 * (1 + std::abs(lt.B(r, 0))));
      EXPECT_NEAR(lv.B(r, 1), v.kut * lt.B(r, 1), 1e-12 * (1 + std::abs(lt.B(r, 1))));
    }
  }
}

TEST(ModelStructure, NegativeBranchesActOnlyWhereTheRotorTurnsBackwards) {
  const Parameters sym = LoadParameters(Table1Path());
  Parameters asym = sym;
  for (int i = kKfvNeg; i < kNumParameters; ++i) {
    asym.structure.negative[static_cast<size_t>(i - kKfvNeg)] = true;
    asym[i] = (0.4 + 0.3 * (i - kKfvNeg)) * sym[PositivePartner(i)];
  }
  std::mt19937_64 rng(5);
  for (int n = 0; n < 40; ++n) {
    StateVector x = RandomState(&rng, 1.0);
    const InputVector u(0.01, 0.003);
    const DisturbanceVector d = DisturbanceVector::Zero();
    StateVector fa, fs;
    // Both rotors forward: the symmetric model exactly.
    ASSERT_TRUE(EvaluateModel(asym, x, u, d, &fa));
    ASSERT_TRUE(EvaluateModel(sym, x, u, d, &fs));
    EXPECT_EQ(fa, fs);
    // Both backwards: the symmetric model with the negative coefficients.
    x(kOmegaM) = -x(kOmegaM);
    x(kOmegaT) = -x(kOmegaT);
    Parameters swapped = sym;
    for (int i = kKfvNeg; i < kNumParameters; ++i) swapped[PositivePartner(i)] = asym[i];
    ASSERT_TRUE(EvaluateModel(asym, x, u, d, &fa));
    ASSERT_TRUE(EvaluateModel(swapped, x, u, d, &fs));
    EXPECT_EQ(fa, fs);
    // Tail backwards only: main rotor terms forward, tail terms negative.
    x(kOmegaM) = -x(kOmegaM);
    Parameters tail = sym;
    for (int i : {kKfhNeg, kKthNeg, kKttNeg}) tail[PositivePartner(i)] = asym[i];
    ASSERT_TRUE(EvaluateModel(asym, x, u, d, &fa));
    ASSERT_TRUE(EvaluateModel(tail, x, u, d, &fs));
    EXPECT_EQ(fa, fs);
  }
}

TEST(ModelStructure, AsymmetricModelIsDifferentiableThroughZeroSpeed) {
  // k w|w| with a coefficient that jumps at w = 0 is still C1: the autodiff
  // Jacobian matches central differences on both sides and across 0.
  Parameters p = LoadParameters(VoltagePath());
  for (int i = kKfvNeg; i < kNumParameters; ++i) {
    p.structure.negative[static_cast<size_t>(i - kKfvNeg)] = true;
    p[i] = 0.6 * p[PositivePartner(i)];
  }
  for (double wt : {-80.0, -1e-3, 0.0, 1e-3, 80.0}) {
    StateVector x;
    x << 0.1, -0.2, 0.3, -0.1, 110.0, wt;
    const InputVector u(0.8, -0.4);
    const Linearization lin = Linearize(p, x, u);
    ASSERT_TRUE(lin.ok);
    for (int j = 0; j < kNx; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(x(j)));
      StateVector xp = x, xm = x, fp, fm;
      xp(j) += h;
      xm(j) -= h;
      ASSERT_TRUE(EvaluateModel(p, xp, u, DisturbanceVector::Zero(), &fp));
      ASSERT_TRUE(EvaluateModel(p, xm, u, DisturbanceVector::Zero(), &fm));
      const StateVector fd = (fp - fm) / (2 * h);
      for (int r = 0; r < kNx; ++r) {
        EXPECT_NEAR(lin.A(r, j), fd(r), 1e-5 * (1 + std::abs(fd(r)))) << "wt " << wt << " A(" << r
                                                                       << "," << j << ")";
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Logs

TEST(ModelStructure, VoltageLogRoundTrip) {
  TempDir dir;
  const std::string path =
      dir.Write("v.csv", "t,u_m,u_t,alpha_v\n0,0.7,0.9,0.01\n0.01,0.8,1.0,0.02\n");
  const Log log = ReadLog(path);
  EXPECT_EQ(log.input, InputKind::kVoltage);
  EXPECT_EQ(log.u[1](0), 0.8);
  EXPECT_EQ(log.u[1](1), 1.0);
  WriteLog(dir.File("w.csv"), log);
  const std::string text = trms::ReadFile(dir.File("w.csv"));
  EXPECT_EQ(text.substr(0, text.find('\n')), "t,u_m,u_t,alpha_v");
  EXPECT_EQ(ReadLog(dir.File("w.csv")).input, InputKind::kVoltage);
  // A torque log stays a torque log.
  EXPECT_EQ(ReadLog(dir.Write("t.csv", "t,tau_m,tau_t,alpha_v\n0,0,0,0\n1,0,0,0\n")).input,
            InputKind::kTorque);
}

TEST(ModelStructure, BadInputColumns) {
  TempDir dir;
  const std::string both = dir.Write(
      "both.csv", "t,tau_m,tau_t,u_m,u_t,alpha_v\n0,0.01,0.003,0.7,0.9,0\n1,0.01,0.003,0.7,0.9,0\n");
  ExpectInputError([&] { ReadLog(both); },
                   {both + ":1", "both torque and voltage", "tau_m, tau_t, u_m, u_t"});
  const std::string mixed = dir.Write("mixed.csv", "t,tau_m,u_t,alpha_v\n0,0.01,0.9,0\n1,0,0,0\n");
  ExpectInputError([&] { ReadLog(mixed); }, {mixed + ":1", "tau_m, u_t"});
  const std::string none = dir.Write("none.csv", "t,alpha_v,alpha_h\n0,0,0\n1,0,0\n");
  ExpectInputError([&] { ReadLog(none); },
                   {none + ":1", "no input column", "tau_m,tau_t", "u_m,u_t"});
  const std::string half = dir.Write("half.csv", "t,u_m,alpha_v\n0,0.7,0\n1,0.7,0\n");
  ExpectInputError([&] { ReadLog(half); }, {half + ":1", "missing required columns: u_t"});
}

TEST(ModelStructure, LogAndModelMustTakeTheSameInput) {
  TempDir dir;
  const Log volts = ReadLog(dir.Write("v.csv", "t,u_m,u_t,alpha_v\n0,0.7,0.9,0\n1,0.7,0.9,0\n"));
  const Log torques =
      ReadLog(dir.Write("t.csv", "t,tau_m,tau_t,alpha_v\n0,0.01,0.003,0\n1,0.01,0.003,0\n"));
  const Parameters tp = LoadParameters(Table1Path());
  const Parameters vp = LoadParameters(VoltagePath());
  EXPECT_NO_THROW(CheckLogInput(volts, vp, "V.yaml"));
  EXPECT_NO_THROW(CheckLogInput(torques, tp, "T.yaml"));
  ExpectInputError([&] { CheckLogInput(volts, tp, "T.yaml"); },
                   {volts.source, "voltage log", "u_m, u_t", "T.yaml", "torque-input",
                    "input: voltage"});
  ExpectInputError([&] { CheckLogInput(torques, vp, "V.yaml"); },
                   {torques.source, "torque log", "tau_m, tau_t", "V.yaml", "voltage-input",
                    "input: torque"});
  // And the plant of a closed loop the model's.
  ExpectInputError([&] { CheckSameInput(vp, "V.yaml", tp, "T.yaml"); },
                   {"T.yaml", "torque-input plant", "V.yaml", "voltage-input model"});
}

// ---------------------------------------------------------------------------
// The fit

// An experiment of the model `p` around its hover with the default
// excitation in p's input unit (for a voltage model: volts, the same torques
// as a torque experiment).
Log ExperimentLog(const Parameters& p, ExcitationType type, uint64_t seed, double duration,
               double noise) {
  const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
  EXPECT_TRUE(hover.converged);
  ExcitationOptions eo = DefaultExcitation(p);
  eo.type = type;
  eo.duration = duration;
  eo.seed = seed;
  Log inputs = InputsFromExcitation(MakeExcitation(hover.u, eo));
  inputs.input = p.structure.input;
  ExperimentOptions xo;
  xo.simulator.rtol = 1e-9;
  xo.simulator.atol = 1e-11;
  xo.noise_sigma = noise;
  xo.noise_seed = seed;
  Log log = SimulateExperiment(p, hover.x, inputs, xo);
  log.source = "volts_" + std::to_string(seed);
  return log;
}

TEST(ModelStructure, DefaultExcitationIsTheTorqueExperimentInVolts) {
  const Parameters v = LoadParameters(VoltagePath());
  const ExcitationOptions t;
  const ExcitationOptions e = DefaultExcitation(v);
  EXPECT_DOUBLE_EQ(e.amplitude_m, t.amplitude_m / v.kum);
  EXPECT_DOUBLE_EQ(e.amplitude_t, t.amplitude_t / v.kut);
  EXPECT_DOUBLE_EQ(e.u_max[0], 2.0);   // 0.03 N m / 0.015 N m/V
  EXPECT_DOUBLE_EQ(e.u_max[1], 2.5);   // 0.01 N m / 0.004 N m/V
  EXPECT_DOUBLE_EQ(e.u_min[1], -2.5);
  const ExcitationOptions same = DefaultExcitation(LoadParameters(Table1Path()));
  EXPECT_EQ(same.amplitude_m, t.amplitude_m);
  EXPECT_EQ(same.u_max[0], t.u_max[0]);
}

// The truth: the example's "true" TRMS behind an actuator 10-20 % away from
// the voltage example's gains.
Parameters VoltageTruth() {
  Parameters p = LoadParameters(SourcePath("data/params/true_example.yaml"));
  p.structure.input = InputKind::kVoltage;
  p.kum = 0.018;  // 1.2 x voltage_example.yaml
  p.kut = 0.0036; // 0.9 x
  return p;
}

TEST(ModelStructure, IdentifyFitsTheActuatorGainsFromVoltsInLogs) {
  const Parameters truth = VoltageTruth();
  const Log a = ExperimentLog(truth, ExcitationType::kMultisine, 1, 40.0, 0.001);
  const Log b = ExperimentLog(truth, ExcitationType::kPrbs, 2, 40.0, 0.001);
  // The start: the shipped voltage example (Table I behind kum = 0.015,
  // kut = 0.004), every constant 10-30 % off, but for b2, the constant that
  // sets a voltage model's torque scale (held by default): known, e.g. from
  // a static test.
  Parameters start = LoadParameters(VoltagePath());
  start.b2 = truth.b2;
  ParameterSpec spec = ParameterSpec::Default(start.structure);
  EXPECT_TRUE(spec.free[kKum] && spec.free[kKut]);
  EXPECT_FALSE(spec.free[kB2]);
  EXPECT_EQ(spec.NumFree(), 25);
  FitOptions o;
  o.num_threads = 2;
  const FitResult r = FitParameters({{"a", &a}, {"b", &b}}, start, spec, o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.estimate.structure, truth.structure);
  EXPECT_NEAR(r.residual_variance, 1.0, 0.1);
  for (size_t q = 0; q < r.free.size(); ++q) {
    const int i = r.free[q];
    if (!r.IsIdentifiable(i)) continue;
    EXPECT_LE(std::abs(r.estimate[i] - truth[i]), 3 * r.std_error[q])
        << ParameterTable()[i].name << ": estimate " << r.estimate[i] << ", truth " << truth[i]
        << ", std error " << r.std_error[q];
  }
  for (int i : {kKum, kKut}) {
    const int q = static_cast<int>(std::find(r.free.begin(), r.free.end(), i) - r.free.begin());
    ASSERT_LT(q, static_cast<int>(r.free.size()));
    ASSERT_TRUE(r.IsIdentifiable(i)) << ParameterTable()[i].name;
    ASSERT_TRUE(std::isfinite(r.std_error[q]));
    EXPECT_LE(std::abs(r.estimate[i] - truth[i]), 3 * r.std_error[q])
        << ParameterTable()[i].name << ": estimate " << r.estimate[i] << ", truth " << truth[i]
        << ", std error " << r.std_error[q];
    // It moved from its start towards the truth.
    EXPECT_LT(std::abs(r.estimate[i] - truth[i]), std::abs(start[i] - truth[i]))
        << ParameterTable()[i].name;
  }
}

// Every torque constant free: the torques of a voltage model have no scale.
// The fit says so before it starts, and how to set it.
TEST(ModelStructure, AllTorqueConstantsFreeIsWarnedAbout) {
  const Parameters vp = LoadParameters(VoltagePath());
  const Log log = ExperimentLog(vp, ExcitationType::kPrbs, 2, 3.0, 0.001);
  ParameterSpec spec = ParameterSpec::Default(vp.structure);
  spec.free[kB2] = true;
  FitOptions o;
  o.max_iterations = 1;
  const FitResult r = FitParameters({{"v", &log}}, vp, spec, o);
  bool warned = false;
  for (const std::string& w : r.warnings) {
    if (w.find("no absolute scale") != std::string::npos) {
      warned = true;
      EXPECT_THAT(w, HasSubstr("`fix`"));
      EXPECT_THAT(w, HasSubstr("b2"));
    }
  }
  EXPECT_TRUE(warned);
  // With b2 held (the default) there is no such warning; a torque model never has it.
  const FitResult held = FitParameters({{"v", &log}}, vp, ParameterSpec::Default(vp.structure), o);
  for (const std::string& w : held.warnings) EXPECT_THAT(w, Not(HasSubstr("no absolute scale")));
  // The symmetry itself: all torque constants x 1.7 give the same motion.
  Parameters scaled = vp;
  for (int i = 0; i < kNumParameters; ++i) {
    if (IsTorqueScale(i) && vp.structure.IsActive(i)) scaled[i] *= 1.7;
  }
  StateVector x;
  x << 0.1, -0.2, 0.3, -0.1, 110.0, 90.0;
  StateVector fa, fb;
  ASSERT_TRUE(EvaluateModel(vp, x, InputVector(0.8, 0.6), DisturbanceVector::Zero(), &fa));
  ASSERT_TRUE(EvaluateModel(scaled, x, InputVector(0.8, 0.6), DisturbanceVector::Zero(), &fb));
  EXPECT_LT((fa - fb).cwiseAbs().maxCoeff(), 1e-12 * fa.cwiseAbs().maxCoeff());
}

TEST(ModelStructure, FitRejectsAMismatchedLogAndInactiveFreeParameters) {
  const Parameters vp = LoadParameters(VoltagePath());
  const Parameters tp = LoadParameters(Table1Path());
  const Log volts = ExperimentLog(vp, ExcitationType::kPrbs, 2, 3.0, 0.001);
  FitOptions o;
  ExpectInputError([&] { FitParameters({{"v", &volts}}, tp, ParameterSpec::Default(), o); },
                   {volts.source, "voltage log", "torque-input"});
  // kum free on a torque model; kfh_neg free on a symmetric one.
  ParameterSpec spec = ParameterSpec::Default();
  EXPECT_FALSE(spec.free[kKum]);
  SetFreeList("`free`", "a1,kum", &spec);
  ExpectInputError([&] { FitParameters({{"v", &volts}}, tp, spec, o); },
                   {"kum", "input: voltage"});
  SetFreeList("`free`", "a1,kfh_neg", &spec);
  ExpectInputError([&] { FitParameters({{"v", &volts}}, vp, spec, o); },
                   {"kfh_neg", "symmetric"});
}

// Torque logs around hover never reverse the tail rotor: the negative-speed
// branch is then not determined, and the fit says so.
TEST(ModelStructure, UnreversedRotorLeavesTheNegativeBranchUndetermined) {
  Parameters truth = LoadParameters(SourcePath("data/params/true_example.yaml"));
  Parameters start = truth;
  start.structure.negative[kKfhNeg - kKfvNeg] = true;
  start.kfh_neg = start.kfh;
  const Log a = ExperimentLog(truth, ExcitationType::kPrbs, 2, 20.0, 0.001);
  ParameterSpec spec = ParameterSpec::Default(start.structure);
  SetFreeList("`free`", "kfh,kfh_neg,kth,Btr,a6", &spec);
  FitOptions o;
  o.num_threads = 2;
  const FitResult r = FitParameters({{"a", &a}}, start, spec, o);
  ASSERT_TRUE(r.ok()) << r.message;
  bool warned = false;
  for (const std::string& w : r.warnings) {
    if (w.find("negative-speed branch") != std::string::npos) {
      warned = true;
      EXPECT_THAT(w, HasSubstr("omega_t < 0 in 0 of"));
      EXPECT_THAT(w, HasSubstr("cannot separate them from kfh"));
      EXPECT_THAT(w, HasSubstr("not determined"));
    }
  }
  EXPECT_TRUE(warned);
  EXPECT_FALSE(r.IsIdentifiable(kKfhNeg));
  EXPECT_TRUE(r.IsIdentifiable(kKfh));
}

// A tail rotor driven through zero both ways: the asymmetric coefficients
// are determined and recovered within 3 sigma.
TEST(ModelStructure, ReversingTheTailRecoversAsymmetricCoefficients) {
  Parameters truth = LoadParameters(SourcePath("data/params/true_example.yaml"));
  for (int i : {kKfhNeg, kKthNeg, kKttNeg}) {
    truth.structure.negative[static_cast<size_t>(i - kKfvNeg)] = true;
  }
  // Backwards the propeller is less efficient: 60 % thrust, 130 % drag.
  truth.kfh_neg = 0.6 * truth.kfh;
  truth.kth_neg = 1.3 * truth.kth;
  truth.ktt_neg = 1.3 * truth.ktt;
  const Equilibrium hover = ComputeEquilibrium(truth, 0, 0);
  ASSERT_TRUE(hover.converged);
  // Main motor at hover with a small PRBS; the tail's torque a PRBS of
  // +-4 mN m around 0: the tail rotor turns both ways.
  ExcitationOptions eo;
  eo.type = ExcitationType::kPrbs;
  eo.duration = 30;
  eo.seed = 7;
  eo.amplitude_m = 0.002;
  eo.amplitude_t = 0.004;
  InputVector center = hover.u;
  center(1) = 0;
  const Log inputs = InputsFromExcitation(MakeExcitation(center, eo));
  ExperimentOptions xo;
  xo.simulator.rtol = 1e-9;
  xo.simulator.atol = 1e-11;
  xo.noise_sigma = 0.001;
  xo.noise_seed = 7;
  const Log log = SimulateExperiment(truth, hover.x, inputs, xo);
  int backwards = 0;
  for (const StateVector& x : log.x) backwards += x(kOmegaT) < 0 ? 1 : 0;
  ASSERT_GT(backwards, static_cast<int>(log.size()) / 5);
  Parameters start = truth;
  for (int i : {kKfhNeg, kKthNeg, kKttNeg}) start[i] = start[PositivePartner(i)];  // symmetric start
  ParameterSpec spec = ParameterSpec::Default(start.structure);
  SetFreeList("`free`", "kfh,kth,ktt,Btr,a6,kfh_neg,kth_neg,ktt_neg", &spec);
  FitOptions o;
  o.num_threads = 2;
  const FitResult r = FitParameters({{"rev", &log}}, start, spec, o);
  ASSERT_TRUE(r.ok()) << r.message;
  for (const std::string& w : r.warnings) EXPECT_THAT(w, Not(HasSubstr("negative-speed")));
  for (size_t q = 0; q < r.free.size(); ++q) {
    const int i = r.free[q];
    ASSERT_TRUE(r.IsIdentifiable(i)) << ParameterTable()[i].name;
    EXPECT_LE(std::abs(r.estimate[i] - truth[i]), 3 * r.std_error[q])
        << ParameterTable()[i].name << ": estimate " << r.estimate[i] << ", truth " << truth[i]
        << ", std error " << r.std_error[q];
  }
  // The negative branch moved from the symmetric start to the truth.
  const int q = static_cast<int>(std::find(r.free.begin(), r.free.end(), kKfhNeg) - r.free.begin());
  EXPECT_LT(r.std_error[q], 0.1 * std::abs(truth.kfh - truth.kfh_neg));
}

}  // namespace
}  // namespace structure_test
}  // namespace trms

// trms identify: fit the model constants to logs (multiple shooting with
// Ceres), with standard errors, identifiability and validation.
//
// Outputs are written only at the end, each atomically. On a failed fit
// (iteration limit, solver failure; a diverged free run is reported, not a
// failure) the exit code is 1, FIT.yaml and the plots are NOT written, and REPORT.json
// (when asked for) is written with "status": "failed" and the reason. Bad
// input exits 2 and writes nothing.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>

#include "cli_util.h"
#include "commands.h"
#include "stages.h"
#include "trms/errors.h"
#include "trms/excitation.h"
#include "trms/fit_report.h"
#include "trms/identify.h"
#include "trms/io.h"
#include "trms/mat_log.h"
#include "trms/offsets.h"
#include "trms/speed_scale.h"
#include "trms/output_policy.h"
#include "trms/parameters.h"
#include "trms/plot.h"

namespace trms::app {

namespace {

std::string BaseName(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

// "--noise 0.001" (sigma x NoiseScale, as trms simulate; it applies to the
// channels the logs have) or "--noise alpha_v=0.001[,omega_m=0.1...]" per
// channel (each must be in a log). Sets *scaled_level for the first form.
void ParseNoise(const std::vector<std::string>& items, std::array<double, kNx>* sigma,
                double* scaled_level) {
  for (const std::string& item : items) {
    if (item.find('=') == std::string::npos) {
      const std::vector<double> v = ParseNumberList("--noise", item);
      if (v.size() != 1 || !(v[0] > 0)) {
        throw InputError("--noise: '" + item + "': expected SIGMA > 0 or CHANNEL=SIGMA");
      }
      *scaled_level = v[0];
      continue;
    }
    std::string rest = item;
    size_t pos = 0;
    while (pos <= rest.size()) {
      const size_t comma = rest.find(',', pos);
      const std::string field = rest.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
      const size_t eq = field.find('=');
      if (eq == std::string::npos) throw InputError("--noise: '" + field + "' is not CHANNEL=SIGMA");
      const std::array<bool, kNx> ch = ParseStateColumns(field.substr(0, eq), "noise_sigma");
      const std::vector<double> v = ParseNumberList("--noise " + field, field.substr(eq + 1));
      if (v.size() != 1 || !(v[0] > 0)) throw InputError("--noise " + field + ": SIGMA must be > 0");
      for (int c = 0; c < kNx; ++c) {
        if (ch[c]) (*sigma)[c] = v[0];
      }
      if (comma == std::string::npos) break;
      pos = comma + 1;
    }
  }
}

// "--quantization alpha_v=0.00307[,alpha_h=0.00307...]": the quantisation
// step per channel [unit] (each must be in a log).
void ParseQuantization(const std::vector<std::string>& items, std::array<double, kNx>* q) {
  for (const std::string& item : items) {
    size_t pos = 0;
    while (pos <= item.size()) {
      const size_t comma = item.find(',', pos);
      const std::string field =
          item.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
      const size_t eq = field.find('=');
      if (eq == std::string::npos) {
        throw InputError("--quantization: '" + field + "' is not CHANNEL=STEP");
      }
      const std::array<bool, kNx> ch = ParseStateColumns(field.substr(0, eq), "quantization");
      const std::vector<double> v = ParseNumberList("--quantization " + field, field.substr(eq + 1));
      if (v.size() != 1 || !(v[0] > 0)) {
        throw InputError("--quantization " + field + ": STEP must be > 0");
      }
      for (int c = 0; c < kNx; ++c) {
        if (ch[c]) (*q)[c] = v[0];
      }
      if (comma == std::string::npos) break;
      pos = comma + 1;
    }
  }
}

}  // namespace

int RunIdentify(const IdentifyArgs& a, std::ostream& out, IdentifyResult* result_out) {
  // --- Inputs (every check before the fit) ---------------------------------
  const Parameters start = LoadParameters(a.params);
  ParameterSpec spec = ParameterSpec::Default(start.structure);
  if (!a.free.empty()) SetFreeList("--free", a.free, &spec);
  if (!a.fix.empty()) SetFixList("--fix", a.fix, &spec);
  for (const std::string& b : a.bounds) ApplyBound(b, &spec);
  CheckStartInBounds(start, spec, a.params);

  IdentifyOptions o;
  o.fit.segment_seconds = a.segment;
  o.fit.substeps = a.substeps;
  o.fit.num_threads = ClampThreads("--threads", a.threads);
  o.fit.max_iterations = a.max_iterations;
  o.fit.loss = ParseLossType(a.loss);
  o.fit.loss_scale = a.loss_scale;
  o.fit.linear_solver = ParseLinearSolver(a.linear_solver);
  o.fit.identifiability_threshold = a.threshold;
  double scaled_noise = 0;
  ParseNoise(a.noise, &o.fit.noise_sigma, &scaled_noise);
  ParseQuantization(a.quantization, &o.fit.quantization);
  if (!a.fit_offsets.empty()) o.fit.fit_offsets = ParseOffsetChannels(a.fit_offsets);
  if (!a.fit_speed_scale.empty()) o.fit.fit_speed_scale = ParseSpeedScaleChannels(a.fit_speed_scale);
  if (!a.channels.empty()) {
    o.fit.use_channel = ParseStateColumns(a.channels, "use_channel");
    o.fit.channels_explicit = true;
  }
  if (!a.first_stage_fix.empty()) {
    o.fit.first_stage_hold = ParameterList("--first-stage-fix", a.first_stage_fix);
  }
  o.init = ParseInitKind(a.init);
  o.init_smoothing_auto = a.init_smoothing == "auto";
  if (!o.init_smoothing_auto) {
    const std::vector<double> v = ParseNumberList("--init-smoothing", a.init_smoothing);
    if (v.size() != 1 || !(v[0] > 0)) {
      throw InputError("--init-smoothing: '" + a.init_smoothing +
                       "' is not a width > 0 [s] or auto");
    }
    o.init_options.smoothing_sigma = v[0];
  }
  o.loose_continuity_auto = a.loose_continuity == "auto";
  if (!o.loose_continuity_auto) {
    const std::vector<double> v = ParseNumberList("--loose-continuity", a.loose_continuity);
    if (v.size() != 1 || !LooseContinuityRatioValid(v[0], o.fit.continuity_sigma_ratio)) {
      throw InputError("--loose-continuity: '" + a.loose_continuity + "' is not a RATIO in [" +
                       FormatDouble(o.fit.continuity_sigma_ratio) + ", 1], 0 (off) or auto");
    }
    o.fit.loose_continuity_ratio = v[0];
  }
  o.auto_fix = a.auto_fix;
  o.max_auto_fix_rounds = a.auto_fix_rounds;
  o.x0_window_seconds = a.x0_window;
  o.prediction_horizon_seconds = a.prediction_horizon;
  o.residual.max_lag = a.residual_lags;
  std::string why;
  if (!o.IsValid(&why)) throw InputError("identify: " + why);

  OutputPlan plan;
  plan.Input("--params", a.params);
  for (const std::string& p : a.logs) plan.Input("--log", p);
  for (const std::string& p : a.validate) plan.Input("--validate", p);
  if (!a.map.empty() && a.map.find('=') == std::string::npos) plan.Input("--map", a.map);
  plan.File("--out", a.out);
  plan.File("--report", a.report);
  plan.Folder("--plots", a.plots);
  plan.Check();
  if (!a.plots.empty() && !GnuplotAvailable()) {
    throw InputError("--plots: gnuplot not found on PATH (scripts/setup.sh installs gnuplot-nox)");
  }

  std::vector<IdentifyLog> train, validate;
  std::map<std::string, int> seen;
  auto unique_name = [&](const std::string& path) {
    const std::string base = BaseName(path);
    const int n = ++seen[base];
    return n == 1 ? base : base + "#" + std::to_string(n);
  };
  const MatColumnMap map = a.map.empty() ? MatColumnMap() : ParseMatColumnMap(a.map);
  for (const std::string& p : a.logs) train.push_back({unique_name(p), ReadAnyLog(p, map)});
  for (const std::string& p : a.validate) validate.push_back({unique_name(p), ReadAnyLog(p, map)});
  for (const std::vector<IdentifyLog>* ls : {&train, &validate}) {
    for (const IdentifyLog& l : *ls) {
      if (l.log.origin.format == "mat") out << DescribeLogOrigin(l.log) << "\n";
    }
  }
  // A voltage log needs a voltage model and the reverse (both files named).
  for (const IdentifyLog& l : train) CheckLogInput(l.log, start, a.params);
  for (const IdentifyLog& l : validate) CheckLogInput(l.log, start, a.params);
  if (scaled_noise > 0) {
    for (int c = 0; c < kNx; ++c) {
      bool present = false;
      for (const IdentifyLog& l : train) present = present || l.log.measured[c];
      if (present && o.fit.noise_sigma[c] == 0) o.fit.noise_sigma[c] = scaled_noise * NoiseScale(c);
    }
  }

  if (!a.quiet) {
    o.fit.progress = [](const FitIteration& it) {
      std::fprintf(stderr,
                   "identify: iter %3d  cost %.6e  dcost %+.3e  |grad|max %.2e  |step| %.2e  "
                   "radius %.1e%s  %.2f s\n",
                   it.iteration, it.cost, -it.cost_change, it.gradient_max_norm, it.step_norm,
                   it.trust_region_radius, it.iteration > 0 && !it.successful ? " (rejected)" : "",
                   it.seconds);
    };
  }

  // --- The fit -----------------------------------------------------------------
  IdentifyResult result = Identify(train, validate, start, spec, o);
  // The library's messages name options by field; the CLI's by flag.
  for (std::string* m : {&result.message, &result.fit.message}) *m = WithFlagNames(*m);
  for (std::vector<std::string>* w : {&result.warnings, &result.fit.warnings}) {
    for (std::string& m : *w) m = WithFlagNames(m);
  }
  if (result_out) *result_out = result;

  // --- Outputs, only now ---------------------------------------------------------
  ReportContext ctx;
  ctx.params_path = a.params;
  ctx.train_paths = a.logs;
  ctx.validate_paths = a.validate;
  out << IdentifyReportText(result, o);
  OutputTransaction outputs;  // every output, or none
  if (!result.ok) {
    if (!a.report.empty()) {
      WriteFileAtomically(a.report, IdentifyReportJson(result, o, train, validate, ctx));
      outputs.Commit();
      Print(out, "  report (status failed): %s\n", a.report.c_str());
    }
    std::fprintf(stderr, "trms identify: fit failed: %s (no %s written)\n", result.message.c_str(),
                 a.out.c_str());
    return kExitFailed;
  }
  std::vector<std::string> pngs;
  if (!a.plots.empty()) pngs = WriteIdentifyPlots(result, train, validate, a.plots);
  if (!a.report.empty()) {
    WriteFileAtomically(a.report, IdentifyReportJson(result, o, train, validate, ctx));
  }
  std::vector<std::string> header = {"Fitted by trms identify from " + a.params +
                                     (result.init == InitKind::kAuto ? " (--init auto)" : "") +
                                     " and the logs:"};
  for (const std::string& p : a.logs) header.push_back("  " + p);
  if (!result.fit.unidentifiable.empty()) {
    std::string names;
    for (int i : result.fit.unidentifiable) {
      names += std::string(names.empty() ? "" : ", ") + ParameterTable()[i].name;
    }
    header.push_back("NOT determined by these logs (values not confident): " + names);
  }
  if (!result.auto_fixed.empty()) {
    std::string names;
    for (int i : result.auto_fixed) {
      names += std::string(names.empty() ? "" : ", ") + ParameterTable()[i].name;
    }
    header.push_back(std::string(result.init == InitKind::kAuto
                                     ? "Held at the --init auto start by --auto-fix: "
                                     : "Held at their INIT value by --auto-fix: ") +
                     names);
  }
  for (const std::string& line : SpeedScaleHeader(result.fit)) header.push_back(WithFlagNames(line));
  if (!a.report.empty()) header.push_back("Standard errors and validation: " + a.report);
  SaveParameters(a.out, result.fit.estimate, header);
  outputs.Commit();
  for (const std::string& png : pngs) Print(out, "  plot: %s\n", png.c_str());
  if (!a.report.empty()) Print(out, "  report: %s\n", a.report.c_str());
  Print(out, "  parameters: %s\n", a.out.c_str());
  return kExitOk;
}

void RegisterIdentify(CLI::App& app, CommandRegistry& registry) {
  auto args = std::make_shared<IdentifyArgs>();
  CLI::App* sub = app.add_subcommand(
      "identify",
      "Fit the model constants to logs (multiple shooting, Ceres) with standard errors, "
      "identifiability analysis and free-run validation");
  sub->add_option("--params", args->params,
                  "Starting parameters (YAML), e.g. data/params/table1.yaml (torque logs) or "
                  "data/params/voltage_example.yaml (`input: voltage`: u_m,u_t logs)")
      ->required();
  sub->add_option("--log", args->logs,
                  "Training log (CSV, or a MATLAB .mat file v5/v7.3); repeatable: the logs share "
                  "one parameter set")
      ->required();
  sub->add_option("--validate", args->validate,
                  "Held-out log (CSV or .mat) for free-run validation only; repeatable");
  sub->add_option("--map", args->map, kMapHelp);
  auto* free = sub->add_option("--free", args->free,
                               "Comma-separated parameters to fit (all others fixed)");
  auto* fix = sub->add_option("--fix", args->fix,
                              "Comma-separated parameters to hold (default free: a1..a7,b1,b2,"
                              "kfv,kfh,ktv,ktm,kth,ktt,Bv,Bh,Fv,Fh,Bmr,Btr,Cc,ah0,kg; a voltage "
                              "model adds kum,kut and holds b2; and the *_neg keys INIT has)");
  free->excludes(fix);
  fix->excludes(free);
  sub->add_option("--first-stage-fix", args->first_stage_fix,
                  "Comma-separated free parameters held at their start in a first stage, then "
                  "freed from its result (segment states carried over), e.g. the couplings "
                  "a2,a3,ktm,ktt,kg of a poor start (docs/identify.md)");
  sub->add_option("--loose-continuity", args->loose_continuity,
                  "Fit first with the continuity defects weighted RATIO x the noise (1: as the "
                  "measurements), then tightened by sqrt(10) a stage to 0.01: widens the basin "
                  "of a far start or of logs that miss states (angles-only); 0: off; auto: " +
                      FormatDouble(kAutoLooseContinuity) +
                      " under --init auto; off under --init params, but a fit on logs without a rotor "
                      "speed that fails, leaves s^2 > 1.2 or residuals the tests flag is repeated "
                      "with it, and the better kept: the retry when it ends below half the first's cost, "
                      "even unconverged (docs/identify.md)")
      ->capture_default_str();
  sub->add_option("--bound", args->bounds,
                  "NAME=LO:HI bounds narrowing the physical domain (either side may be empty); "
                  "repeatable");
  sub->add_option("--segment", args->segment, "Shooting segment length [s]")->capture_default_str();
  sub->add_option("--substeps", args->substeps, "RK4 steps per sample in the residuals")
      ->capture_default_str();
  sub->add_option("--threads", args->threads, "Threads (Ceres evaluation, linear solver, covariance)")
      ->capture_default_str();
  sub->add_option("--max-iterations", args->max_iterations,
                  "Levenberg-Marquardt iterations per stage (--loss, --loose-continuity and "
                  "--first-stage-fix add stages); reaching the limit in the last is a failed fit")
      ->capture_default_str();
  sub->add_option("--loss", args->loss, "Robust loss per sample: none|huber|cauchy")
      ->capture_default_str();
  sub->add_option("--loss-scale", args->loss_scale, "Robust loss scale, in noise standard deviations")
      ->capture_default_str();
  sub->add_option("--linear-solver", args->linear_solver,
                  "sparse_normal_cholesky|sparse_schur|dense_schur|iterative_schur "
                  "(sparse_normal_cholesky repeats to the bit for a given --threads; "
                  "sparse_schur is ~7 % faster, but its threaded elimination differs in the "
                  "last digits from run to run with --threads > 1)")
      ->capture_default_str();
  sub->add_option("--noise", args->noise,
                  "Noise level: SIGMA (x (1,1,10,10,100,100) on angles, rates, rotor speeds, as "
                  "trms simulate --noise) or CHANNEL=SIGMA[,...]; default: estimated per log");
  sub->add_option("--quantization", args->quantization,
                  "Quantised channels: CHANNEL=STEP[,...] (e.g. alpha_v=0.00307 for 2048 counts/rev); "
                  "noise weight sqrt(SIGMA^2 + STEP^2/12) with --noise, else max(estimate, STEP/sqrt(12))");
  sub->add_option("--fit-offsets", args->fit_offsets,
                  "Encoder offsets: fit one angle offset per training log and channel "
                  "(alpha_v and/or alpha_h; y_logged = x + offset), reported with its std error");
  sub->add_option("--fit-speed-scale", args->fit_speed_scale,
                  "Rotor speeds in arbitrary units (tacho volts, krpm): fit one scale per listed "
                  "channel (omega_m and/or omega_t), shared by every log: rad/s = scale x logged "
                  "value; reported with its std error (the fitted model stays in rad/s)");
  sub->add_option("--channels", args->channels,
                  "State channels used in the fit (default: every channel a log has)");
  sub->add_option("--init", args->init,
                  "Start of the free constants: params (the --params file's values) or auto "
                  "(computed from the logs by equation error; needs omega_m, omega_t in every "
                  "log; fixed constants, bounds and the model structure still come from --params)")
      ->capture_default_str();
  sub->add_option("--init-smoothing", args->init_smoothing,
                  "--init auto: width (standard deviation) of the Gaussian kernel that smooths "
                  "the logs before their derivatives are taken [s], or auto: 0.04 s, and 0.1 s "
                  "as well when that fit fails, leaves s^2 > 1.2 or leaves residuals the residual "
                  "tests flag (kept: the second when it ends below half the first's cost, even "
                  "unconverged; else the converged one, or the lower in cost when both or neither "
                  "converged; docs/identify.md)")
      ->capture_default_str();
  sub->add_flag("--auto-fix", args->auto_fix,
                "Fix the parameters the data cannot determine at their INIT value and fit again");
  sub->add_option("--auto-fix-rounds", args->auto_fix_rounds, "Maximum --auto-fix rounds")
      ->capture_default_str();
  sub->add_option("--identifiability-threshold", args->threshold,
                  "Relative standard error above which a parameter is not determined")
      ->capture_default_str();
  sub->add_option("--x0-window", args->x0_window,
                  "Held-out logs: fit the initial state on this first part [s] (with --fit-offsets: the offsets on the whole log, in windows this long)")
      ->capture_default_str();
  sub->add_option("--prediction-horizon", args->prediction_horizon,
                  "k-step validation: restart from the state estimated on the past S s every S s "
                  "and predict S ahead (MATLAB's compare kstep) [s]")
      ->capture_default_str();
  sub->add_option("--residual-lags", args->residual_lags,
                  "Residual tests (as MATLAB's resid): autocorrelation lags 1..N and "
                  "cross-correlation lags -N..N with each input")
      ->capture_default_str();
  sub->add_option("--out", args->out, "Fitted parameters (YAML, schema of table1.yaml)")->required();
  sub->add_option("--report", args->report, "Report (JSON): estimates, std errors, covariance, ...");
  sub->add_option("--plots", args->plots, "Folder for measured-vs-simulated plots (PNG + CSV)");
  sub->add_flag("--quiet", args->quiet, "No per-iteration progress on stderr");
  registry.Add(sub, [args]() { return RunIdentify(*args, std::cout); });
}

}  // namespace trms::app

// trms simulate: a log (and its plot) from a parameter file and an input
// sequence or a built-in identification experiment.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "cli_util.h"
#include "commands.h"
#include "trms/closed_loop_excitation.h"
#include "trms/controller_config.h"
#include "trms/errors.h"
#include "trms/io.h"
#include "trms/experiment.h"
#include "trms/mat_log.h"
#include "trms/parameters.h"

namespace trms::app {

namespace {
struct SimulateArgs {
  std::string params, inputs, excitation = "", x0, columns, out, plot, method = "adams";
  std::string map, mat_version = "5";
  std::string closed_loop, hover, inputs_out;  // hover empty: 0,0
  double duration = 60, dt = 0.01, rtol = 1e-8, atol = 1e-10, noise = 0;
  double amplitude_m = -1, amplitude_t = -1, f_min = -1, f_max = -1;
  uint64_t seed = 1;
  bool no_plot = false;
};

// The excitation options of the flags, around the hover input `u_hover`.
ExcitationOptions ExcitationOfArgs(const SimulateArgs& a, const Parameters& params) {
  ExcitationOptions eo = DefaultExcitation(params);
  eo.type = ParseExcitationType(a.excitation);
  eo.duration = a.duration;
  eo.dt = a.dt;
  eo.seed = a.seed;
  if (a.amplitude_m >= 0) eo.amplitude_m = a.amplitude_m;
  if (a.amplitude_t >= 0) eo.amplitude_t = a.amplitude_t;
  if (a.f_min > 0) eo.f_min = a.f_min;
  if (a.f_max > 0) eo.f_max = a.f_max;
  return eo;
}

SimulatorOptions SimulatorOfArgs(const SimulateArgs& a) {
  SimulatorOptions so;
  so.rtol = a.rtol;
  so.atol = a.atol;
  if (a.method == "bdf") {
    so.method = SimulatorOptions::Method::kBdf;
  } else if (a.method != "adams") {
    throw InputError("--method: '" + a.method + "' (expected adams or bdf)");
  }
  std::string why;
  if (!so.IsValid(&why)) throw InputError("--rtol/--atol: " + why);
  return so;
}

std::string PlotPath(const SimulateArgs& a) {
  return a.plot.empty() ? ReplaceExtension(a.out, ".png") : a.plot;
}

// Writes --out (and its plot, and `extra` logs): all or nothing. A .mat log
// is plotted from a CSV copy beside it, removed afterwards.
void WriteOutputs(const SimulateArgs& a, const Log& log, const std::string& title,
                  const std::vector<std::pair<std::string, const Log*>>& extra = {}) {
  const MatVersion mat_version = ParseMatVersion(a.mat_version);
  const bool mat = IsMatPath(a.out);
  std::string plot_csv = a.out;
  struct RemoveCopy {
    std::string path;
    ~RemoveCopy() { if (!path.empty()) std::remove(path.c_str()); }
  } copy;
  if (mat && !a.no_plot) {
    const std::filesystem::path out(a.out);
    plot_csv = ((out.has_parent_path() ? out.parent_path() : std::filesystem::path(".")) /
                ("." + out.filename().string() + ".plotXXXXXX"))
                   .string();
    const int fd = mkstemp(plot_csv.data());
    if (fd < 0) throw InputError("--out " + a.out + ": cannot write in its folder");
    ::close(fd);
    copy.path = plot_csv;
    WriteLog(plot_csv, log);
  }
  OutputTransaction outputs;
  WriteAnyLog(a.out, log, mat_version);
  for (const auto& [path, extra_log] : extra) WriteAnyLog(path, *extra_log, mat_version);
  if (!a.no_plot) PlotLog(log, plot_csv, PlotPath(a), title);
  outputs.Commit();
}

std::string MatNote(const SimulateArgs& a) {
  return IsMatPath(a.out)
             ? " (MAT v" + std::string(MatVersionName(ParseMatVersion(a.mat_version))) + ")"
             : std::string();
}

// The default --inputs-out: the --out name with `_inputs` before its
// extension (log.csv -> log_inputs.csv, run.mat -> run_inputs.mat).
std::string DefaultInputsOut(const std::string& out) {
  const std::filesystem::path p(out);
  return (p.parent_path() / (p.stem().string() + "_inputs" + p.extension().string())).string();
}

// --closed-loop: the excitation added to a hover-LQR's output
// (closed_loop_excitation.h); writes the expected log and the inputs to play.
int RunClosedLoop(const SimulateArgs& a) {
  const std::string inputs_out = a.inputs_out.empty() ? DefaultInputsOut(a.out) : a.inputs_out;
  OutputPlan plan;
  plan.Input("--params", a.params);
  plan.Input("--closed-loop", a.closed_loop);
  plan.File("--out", a.out);
  plan.File(a.inputs_out.empty() ? "--inputs-out (default)" : "--inputs-out", inputs_out);
  if (!a.no_plot) plan.File(a.plot.empty() ? "--plot (default)" : "--plot", PlotPath(a));
  plan.Check();
  ParseMatVersion(a.mat_version);
  const std::string hover_text = a.hover.empty() ? "0,0" : a.hover;
  const std::vector<double> hover = ParseNumberList("--hover", hover_text);
  if (hover.size() != 2) {
    throw InputError("--hover " + hover_text + ": expected ALPHA_V,ALPHA_H [rad]");
  }
  const Parameters params = LoadParameters(a.params);
  const ControllerConfig config = LoadControllerConfig(a.closed_loop);
  ExcitationOptions eo = ExcitationOfArgs(a, params);
  for (int j = 0; j < kNu; ++j) {  // the excitation stays inside the controller's box
    eo.u_min[j] = config.u_min(j);
    eo.u_max[j] = config.u_max(j);
  }
  ClosedLoopExcitationOptions co;
  co.alpha_v = hover[0];
  co.alpha_h = hover[1];
  co.noise_sigma = a.noise;
  co.noise_seed = a.seed;
  if (!a.columns.empty()) co.columns = ParseStateColumns(a.columns);
  co.simulator = SimulatorOfArgs(a);
  const HoverLqrDesign lqr = DesignHoverLqr(params, config, co.alpha_v, co.alpha_h);
  const InputSequence dither = DitherOf(MakeExcitation(lqr.u_hover, eo), lqr.u_hover);
  const ClosedLoopExcitationResult r = SimulateClosedLoopExcitation(params, config, dither, co);
  const std::string source = a.excitation + " excitation in closed loop (" + a.closed_loop + ")";
  WriteOutputs(a, r.log, "trms simulate: " + source + " (" + a.params + ")",
               {{inputs_out, &r.inputs}});
  char verdict[400];
  if (r.diverged) {
    std::snprintf(verdict, sizeof verdict, "DIVERGED at t = %.2f s (%s)", r.diverged_at,
                  r.divergence.c_str());
  } else {
    std::snprintf(verdict, sizeof verdict, "stable (max angle deviation %.3g rad)", r.max_deviation);
  }
  std::printf("trms simulate: closed-loop %s at hover %s rad, %zu samples, %.1f%% on a bound "
              "(%s %zu, %s %zu), %s -> %s%s, inputs %s\n",
              a.excitation.c_str(), hover_text.c_str(), r.samples, 100.0 * r.saturation_share,
              InputName(params.structure.input, 0), r.on_bound[0],
              InputName(params.structure.input, 1), r.on_bound[1], verdict, a.out.c_str(),
              MatNote(a).c_str(), inputs_out.c_str());
  if (!a.no_plot) std::printf("  plot: %s\n", PlotPath(a).c_str());
  return r.diverged ? kExitFailed : kExitOk;
}

int RunSimulate(const SimulateArgs& a) {
  if (!a.closed_loop.empty()) return RunClosedLoop(a);
  const std::string plot = PlotPath(a);
  OutputPlan plan;
  plan.Input("--params", a.params);
  plan.Input("--inputs", a.inputs);
  if (!a.map.empty() && a.map.find('=') == std::string::npos) plan.Input("--map", a.map);
  plan.File("--out", a.out);
  if (!a.no_plot) plan.File(a.plot.empty() ? "--plot (default)" : "--plot", plot);
  plan.Check();
  ParseMatVersion(a.mat_version);  // a bad --mat-version fails before any work
  if (!a.map.empty() && !IsMatPath(a.inputs)) {
    throw InputError("--map: for a .mat --inputs file (--inputs " +
                     (a.inputs.empty() ? std::string("not given") : a.inputs) + ")");
  }
  const Parameters params = LoadParameters(a.params);
  Log inputs;
  std::string source;
  if (!a.inputs.empty()) {
    LogReadOptions ro;
    ro.require_state = false;
    inputs = ReadAnyLog(a.inputs, a.map.empty() ? MatColumnMap() : ParseMatColumnMap(a.map), ro);
    CheckLogInput(inputs, params, a.params);
    source = a.inputs;
    if (inputs.origin.format == "mat") std::printf("%s\n", DescribeLogOrigin(inputs).c_str());
  } else {
    const Equilibrium hover = ComputeEquilibrium(params, 0, 0);
    if (!hover.converged) {
      throw InputError(a.params + ": no hover equilibrium found for these parameters (residual " +
                       std::to_string(hover.residual) + ")");
    }
    const ExcitationOptions eo = ExcitationOfArgs(a, params);
    inputs = InputsFromExcitation(MakeExcitation(hover.u, eo));
    inputs.input = params.structure.input;
    source = a.excitation + " excitation";
  }
  StateVector x0;
  if (!a.x0.empty()) {
    x0 = ParseState("--x0", a.x0);
  } else {
    x0 = ComputeEquilibrium(params, 0, 0).x;
  }
  ExperimentOptions xo;
  xo.simulator = SimulatorOfArgs(a);
  xo.noise_sigma = a.noise;
  xo.noise_seed = a.seed;
  if (!a.columns.empty()) xo.columns = ParseStateColumns(a.columns);
  const Log log = SimulateExperiment(params, x0, inputs, xo);
  WriteOutputs(a, log, "trms simulate: " + source + " (" + a.params + ")");
  std::printf("trms simulate: %s, %zu rows over %.3f s -> %s%s\n", source.c_str(), log.size(),
              log.t.back() - log.t.front(), a.out.c_str(), MatNote(a).c_str());
  if (!a.no_plot) std::printf("  plot: %s\n", plot.c_str());
  return kExitOk;
}
}  // namespace

void RegisterSimulate(CLI::App& app, CommandRegistry& registry) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "Simulate the TRMS (CVODE) on an input file or a built-in experiment; write a log and a plot");
  sub->add_option("--params", args->params, "Parameter file (YAML), e.g. data/params/table1.yaml")
      ->required();
  auto* inputs = sub->add_option("--inputs", args->inputs,
                                 "Input CSV (or .mat) with t,tau_m,tau_t [s, N m], or t,u_m,u_t [s, V] "
                                 "for an `input: voltage` model (optionally d_v,d_h)");
  sub->add_option("--map", args->map, kMapHelp);
  auto* exc = sub->add_option("--excitation", args->excitation,
                              "Built-in experiment around hover: multisine|prbs|chirp|step");
  inputs->excludes(exc);
  exc->excludes(inputs);
  sub->add_option("--closed-loop", args->closed_loop,
                  "Controller file (YAML, e.g. data/controllers/default.yaml; its delta [s], Q, R "
                  "and input box u_min/u_max [N m, or V for a voltage model]): play --excitation "
                  "as a dither added to a hover-LQR's output (designed at --hover with Q, R; acting "
                  "every --dt = delta on the measured state, with --noise), clamped to the box. "
                  "Writes the expected log (--out) and the inputs to play on the rig "
                  "(--inputs-out). Exit 1 when the loop diverges (an angle leaves the reference by "
                  "0.5 rad)");
  sub->add_option("--hover", args->hover,
                  "Hover reference ALPHA_V,ALPHA_H [rad] of --closed-loop (default 0,0)");
  sub->add_option("--inputs-out", args->inputs_out,
                  "Input file to play (--closed-loop): t,tau_m,tau_t [s, N m] or t,u_m,u_t [s, V] "
                  "by the model's input, as --inputs reads it (default: the --out name with "
                  "_inputs before the extension)");
  sub->add_option("--duration", args->duration, "Experiment length [s] (excitation)")
      ->capture_default_str();
  sub->add_option("--dt", args->dt, "Sample time [s] (excitation)")->capture_default_str();
  sub->add_option("--seed", args->seed, "Seed of the excitation and the noise")
      ->check(SeedValidator())
      ->capture_default_str();
  sub->add_option("--amplitude-m", args->amplitude_m,
                  "Main input excitation amplitude [N m; V for a voltage model] (default "
                  "0.005 N m, in V 0.005 / kum)");
  sub->add_option("--amplitude-t", args->amplitude_t,
                  "Tail input excitation amplitude [N m; V for a voltage model] (default "
                  "0.003 N m, in V 0.003 / kut)");
  sub->add_option("--f-min", args->f_min, "Lowest excitation frequency [Hz] (default 0.02)");
  sub->add_option("--f-max", args->f_max, "Highest excitation frequency [Hz] (default 1)");
  sub->add_option("--x0", args->x0,
                  "Initial state alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t "
                  "[rad, rad/s] (default: hover)");
  sub->add_option("--rtol", args->rtol, "CVODE relative tolerance")->capture_default_str();
  sub->add_option("--atol", args->atol, "CVODE absolute tolerance")->capture_default_str();
  sub->add_option("--method", args->method, "CVODE method: adams (default) or bdf (stiff sets)")
      ->capture_default_str();
  sub->add_option("--noise", args->noise,
                  "Gaussian measurement noise level SIGMA: sigma = SIGMA x (1, 1, 10, 10, 100, "
                  "100) on (angles, rates, rotor speeds) [rad, rad/s]")
      ->capture_default_str();
  sub->add_option("--columns", args->columns,
                  "State columns to log, e.g. alpha_v,alpha_h (default: all six)");
  sub->add_option("--out", args->out,
                  "Output log: CSV, or a MATLAB file when it ends in .mat (one N x 1 variable per "
                  "column: t, tau_m|u_m, ...)")
      ->required();
  sub->add_option("--mat-version", args->mat_version, "MAT file version of a .mat --out: 5 or 7.3")
      ->capture_default_str();
  sub->add_option("--plot", args->plot, "Plot file (PNG; default: the log's name with .png)");
  sub->add_flag("--no-plot", args->no_plot, "Do not plot");
  registry.Add(sub, [args]() {
    if (!args->closed_loop.empty()) {
      if (!args->inputs.empty()) {
        throw InputError("simulate: --closed-loop plays a built-in --excitation, not an --inputs "
                         "file: give --excitation TYPE instead of --inputs");
      }
      if (args->excitation.empty()) {
        throw InputError("simulate: --closed-loop needs --excitation TYPE (the dither to add)");
      }
      if (!args->x0.empty()) {
        throw InputError("simulate: --closed-loop starts at its --hover; --x0 is not used with it");
      }
    } else {
      for (const auto& [flag, value] : {std::pair<const char*, bool>{"--hover", !args->hover.empty()},
                                        {"--inputs-out", !args->inputs_out.empty()}}) {
        if (value) throw InputError(std::string("simulate: ") + flag + " is for --closed-loop");
      }
    }
    if (args->inputs.empty() && args->excitation.empty()) {
      throw InputError("simulate: give --inputs FILE or --excitation TYPE");
    }
    // Bounded: SIGMA x 100 on the rotor speeds must stay a number the log
    // reader accepts (1e308 wrote inf).
    if (!(args->noise >= 0 && args->noise <= 1e3)) {
      throw InputError("--noise " + FormatDouble(args->noise) + ": must be in [0, 1000]");
    }
    return RunSimulate(*args);
  });
}

}  // namespace trms::app

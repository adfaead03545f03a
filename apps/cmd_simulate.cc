// trms simulate: a log (and its plot) from a parameter file and an input
// sequence or a built-in identification experiment.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "cli_util.h"
#include "commands.h"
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
  double duration = 60, dt = 0.01, rtol = 1e-8, atol = 1e-10, noise = 0;
  double amplitude_m = -1, amplitude_t = -1, f_min = -1, f_max = -1;
  uint64_t seed = 1;
  bool no_plot = false;
};

int RunSimulate(const SimulateArgs& a) {
  const std::string plot = a.plot.empty() ? ReplaceExtension(a.out, ".png") : a.plot;
  OutputPlan plan;
  plan.Input("--params", a.params);
  plan.Input("--inputs", a.inputs);
  if (!a.map.empty() && a.map.find('=') == std::string::npos) plan.Input("--map", a.map);
  plan.File("--out", a.out);
  if (!a.no_plot) plan.File(a.plot.empty() ? "--plot (default)" : "--plot", plot);
  plan.Check();
  const MatVersion mat_version = ParseMatVersion(a.mat_version);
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
    ExcitationOptions eo = DefaultExcitation(params);
    eo.type = ParseExcitationType(a.excitation);
    eo.duration = a.duration;
    eo.dt = a.dt;
    eo.seed = a.seed;
    if (a.amplitude_m >= 0) eo.amplitude_m = a.amplitude_m;
    if (a.amplitude_t >= 0) eo.amplitude_t = a.amplitude_t;
    if (a.f_min > 0) eo.f_min = a.f_min;
    if (a.f_max > 0) eo.f_max = a.f_max;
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
  xo.simulator.rtol = a.rtol;
  xo.simulator.atol = a.atol;
  if (a.method == "bdf") {
    xo.simulator.method = SimulatorOptions::Method::kBdf;
  } else if (a.method != "adams") {
    throw InputError("--method: '" + a.method + "' (expected adams or bdf)");
  }
  std::string why;
  if (!xo.simulator.IsValid(&why)) throw InputError("--rtol/--atol: " + why);
  xo.noise_sigma = a.noise;
  xo.noise_seed = a.seed;
  if (!a.columns.empty()) xo.columns = ParseStateColumns(a.columns);
  const Log log = SimulateExperiment(params, x0, inputs, xo);
  // A .mat log is plotted from a CSV copy beside it, removed afterwards.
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
  // The log and its plot, both or neither.
  OutputTransaction outputs;
  WriteAnyLog(a.out, log, mat_version);
  if (!a.no_plot) PlotLog(log, plot_csv, plot, "trms simulate: " + source + " (" + a.params + ")");
  outputs.Commit();
  std::printf("trms simulate: %s, %zu rows over %.3f s -> %s%s\n", source.c_str(), log.size(),
              log.t.back() - log.t.front(), a.out.c_str(),
              mat ? (" (MAT v" + std::string(MatVersionName(mat_version)) + ")").c_str() : "");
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

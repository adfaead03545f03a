// The stages of `trms pipeline` as in-process functions: the very code the
// subcommands `identify`, `tune` and `validate` run (cmd_identify.cc,
// cmd_tune.cc, cmd_validate.cc), with their flags as structs, their stdout
// summary written to a stream, and their typed result handed back so that the
// pipeline renders its summary from the structs (no child processes, no JSON
// read back).
//
// Each returns the command's exit code (kExitOk, or kExitFailed for a failed
// fit / verdict) and throws InputError (exit kExitError) on bad input, as the
// subcommand does.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "trms/identify.h"
#include "trms/tracking_validation.h"
#include "trms/tuning.h"

namespace trms::app {

// The flags of `trms identify` (defaults as on the command line).
struct IdentifyArgs {
  std::string params, free, fix, first_stage_fix, loss = "none", linear_solver = "sparse_normal_cholesky", channels;
  std::string out, report, plots;
  std::string map;  // MAT files' column mapping (trms/mat_log.h)
  std::vector<std::string> logs, validate, bounds, noise, quantization;
  std::string init = "params";  // --init auto|params
  std::string fit_offsets;      // --fit-offsets alpha_v,alpha_h (offsets.h)
  std::string fit_speed_scale;  // --fit-speed-scale omega_m,omega_t (speed_scale.h)
  double segment = 1.0, loss_scale = 2.0, threshold = 0.5, x0_window = 2.0,
         prediction_horizon = 1.0;
  std::string init_smoothing = "auto";    // --init-smoothing SECONDS|auto
  std::string loose_continuity = "auto";  // --loose-continuity RATIO|auto
  int substeps = 1, threads = 1, max_iterations = 100, auto_fix_rounds = 3, residual_lags = 25;
  bool auto_fix = false, quiet = false;
};

// The flags of `trms tune`.
struct TuneArgs {
  std::string model, controller, report_from, out, report, plots, cost = "ise",
                                                               robust_stat = "mean";
  std::string q_min, q_max, r_min, r_max, mu_range, gamma_range;
  std::vector<std::string> scenarios;
  int64_t budget = 1500;
  double time_limit = 0, effort_weight = 0, sigma0 = 0.1;
  // robust < 0: the default count (kDefaultRobustPlants without --nominal, else 0).
  int threads = 0, robust = -1, population = 0, restarts = 0;
  uint64_t seed = 1;
  bool mpi = false, quiet = false;
  bool nominal = false;  // --nominal: the nominal plant only, no robustness check
};

// The flags of `trms validate`.
struct ValidateArgs {
  std::string model, controller, plant, report_from, out, baseline;
  std::string recorded, map;  // a log of the controller on the rig, its MAT mapping
  std::string estimator;      // controller file whose `estimator` runs on measured scenarios
  std::vector<std::string> scenarios;
  int monte_carlo = 0;
  int threads = 0;
  uint64_t seed = 1;
  bool no_plots = false;
  bool quiet = false;
  bool accurate = false;  // the plant by CVODE at rtol 1e-10 instead of Dormand-Prince
};

// `result` (optional) receives the typed result when the stage got that far.
int RunIdentify(const IdentifyArgs& a, std::ostream& out, IdentifyResult* result = nullptr);
int RunTune(const TuneArgs& a, std::ostream& out, TuningResult* result = nullptr);
int RunValidate(const ValidateArgs& a, std::ostream& out, ValidationReport* result = nullptr);

}  // namespace trms::app

// Log files: CSV with a header row, SI units (data/README.md).
//
//   t,tau_m,tau_t,alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t[,d_v,d_h]
//   t,u_m,u_t,alpha_v,...                                   (a voltage log)
//
// Row k holds the state at t_k and the input applied on [t_k, t_{k+1}). Column
// order is free; any subset of the state columns may be present (a rig that
// measures only the angles); t and one pair of input columns are required:
// tau_m, tau_t [N m] (a torque log) or u_m, u_t [V] (a voltage log, for a
// parameter file with `input: voltage`), never both.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "trms/model.h"

namespace trms {

// What a log was read from, for reports: a CSV file, or a MAT file
// (trms/mat_log.h) with its version and, per log column, the variable (and
// column) it came from.
struct LogOrigin {
  std::string format = "csv";  // "csv" or "mat"
  std::string version;         // "5" or "7.3" for a MAT file
  std::vector<std::pair<std::string, std::string>> variables;  // column -> "simin:2"
};

struct Log {
  std::string source;                 // file it was read from (for messages)
  LogOrigin origin;
  std::vector<double> t;              // [s], strictly increasing
  InputKind input = InputKind::kTorque;  // tau_m,tau_t [N m] or u_m,u_t [V]
  std::vector<InputVector> u;         // [N m] or [V] (input)
  std::vector<StateVector> x;         // [rad, rad/s]; unmeasured entries are 0
  std::array<bool, kNx> measured{};   // which state columns the log has
  bool has_disturbance = false;
  std::vector<DisturbanceVector> d;   // [N m]; empty unless has_disturbance
  size_t size() const { return t.size(); }
  int NumMeasured() const;
};

struct LogReadOptions {
  bool require_state = true;  // at least one state column (false for input files)
  size_t min_rows = 2;
};

// Reads a log; throws InputError with file:line and column for NaN/Inf,
// non-numeric fields, non-increasing time, missing required or unknown
// columns, duplicate columns and ragged rows.
Log ReadLog(const std::string& path, const LogReadOptions& options = LogReadOptions());

// Throws InputError when the log's input kind is not the model's: a voltage
// log for a torque-input parameter file or the reverse, naming the log, its
// input columns and `params_source` (the parameter file).
void CheckLogInput(const Log& log, const Parameters& p, const std::string& params_source);

// Writes a log atomically: the input columns of log.input (tau_m,tau_t or
// u_m,u_t), the state columns measured in the log, and d_v,d_h when
// has_disturbance.
void WriteLog(const std::string& path, const Log& log);

// Parses a comma-separated list of state column names ("alpha_v,alpha_h");
// throws InputError naming the unknown one.
// `field` names the option in messages, in backquotes (the CLI turns
// `columns`, `use_channel`, `noise_sigma` into its flags).
std::array<bool, kNx> ParseStateColumns(const std::string& list,
                                        const std::string& field = "columns");

// The largest magnitude a log value may have: beyond any TRMS quantity in SI
// units (rad, rad/s, N m, s), and far below where the fit's sums overflow.
constexpr double kMaxLogMagnitude = 1e9;

}  // namespace trms

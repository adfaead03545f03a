#include "cli_util.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <thread>

#include "trms/errors.h"
#include "trms/io.h"

namespace trms::app {

std::vector<double> ParseNumberList(const std::string& flag, const std::string& text) {
  std::vector<double> out;
  std::istringstream ss(text);
  std::string field;
  while (std::getline(ss, field, ',')) {
    char* end = nullptr;
    const double v = std::strtod(field.c_str(), &end);
    if (field.empty() || *end != '\0' || !std::isfinite(v)) {
      throw InputError(flag + ": '" + Printable(field) + "' is not a finite number (in '" +
                       Printable(text) + "')");
    }
    out.push_back(v);
  }
  return out;
}

StateVector ParseState(const std::string& flag, const std::string& text) {
  const std::vector<double> v = ParseNumberList(flag, text);
  if (v.size() != static_cast<size_t>(kNx)) {
    throw InputError(flag + ": expected 6 comma-separated numbers " +
                     "(alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t), got " +
                     std::to_string(v.size()));
  }
  StateVector x;
  for (int i = 0; i < kNx; ++i) x(i) = v[i];
  return x;
}

std::string ReplaceExtension(const std::string& path, const std::string& ext) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + ext;
  return path.substr(0, dot) + ext;
}

namespace {

// Library field -> CLI flag (the fields of the option structs that the
// subcommands fill from their flags).
const std::map<std::string, std::string>& FlagOfField() {
  static const std::map<std::string, std::string> table = {
      {"auto_fix", "--auto-fix"},
      {"bound", "--bound"},
      {"budget", "--budget"},
      {"columns", "--columns"},
      {"distribution", "--report-from"},
      {"dt", "--dt"},
      {"excitation", "--excitation"},
      {"fit_offsets", "--fit-offsets"},
      {"fit_speed_scale", "--fit-speed-scale"},
      {"fix", "--fix"},
      {"free", "--free"},
      {"hover", "--hover"},
      {"init", "--init"},
      {"smoothing_sigma", "--init-smoothing"},
      {"linear_solver", "--linear-solver"},
      {"logs", "--log"},
      {"loss", "--loss"},
      {"map", "--map"},
      {"mat_version", "--mat-version"},
      {"max_iterations", "--max-iterations"},
      {"monte_carlo", "--monte-carlo"},
      {"mpi", "--mpi"},
      {"noise_sigma", "--noise"},
      {"prediction_horizon", "--prediction-horizon"},
      {"quantization", "--quantization"},
      {"residual_lags", "--residual-lags"},
      {"robust", "--robust"},
      {"scenarios", "--scenario"},
      {"segment_seconds", "--segment"},
      {"threads", "--threads"},
      {"time_limit_s", "--time-limit"},
      {"use_channel", "--channels"},
  };
  return table;
}

}  // namespace

std::string WithFlagNames(const std::string& message) {
  std::string out;
  size_t pos = 0;
  while (pos < message.size()) {
    const size_t open = message.find('`', pos);
    if (open == std::string::npos) break;
    const size_t close = message.find('`', open + 1);
    if (close == std::string::npos) break;
    const auto it = FlagOfField().find(message.substr(open + 1, close - open - 1));
    if (it == FlagOfField().end()) {
      out += message.substr(pos, close - pos);  // not a flag: left as it is
      pos = close;
      continue;
    }
    out += message.substr(pos, open - pos) + it->second;
    pos = close + 1;
  }
  return out + message.substr(std::min(pos, message.size()));
}

std::string ErrorMessage(const std::exception& e) { return WithFlagNames(e.what()); }

void Print(std::ostream& out, const char* format, ...) {
  va_list args;
  va_start(args, format);
  va_list copy;
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, format, copy);
  va_end(copy);
  std::string text(n > 0 ? static_cast<size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(text.data(), text.size() + 1, format, args);
  va_end(args);
  out << text;
}

CLI::Validator SeedValidator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::string kMax = "18446744073709551615";
        bool digits = !text.empty() && text.size() <= kMax.size();
        for (char c : text) digits = digits && c >= '0' && c <= '9';
        if (!digits || (text.size() == kMax.size() && text > kMax)) {
          return "'" + Printable(text) + "' is not an integer in [0, 2^64 - 1]";
        }
        return std::string();
      },
      "SEED in [0, 2^64)", "seed");
}

int ClampThreads(const std::string& flag, long long requested) {
  if (requested < 0) {
    throw InputError(flag + " " + std::to_string(requested) + ": must be >= 0 (0: every core)");
  }
  const unsigned hw_raw = std::thread::hardware_concurrency();
  const long long hw = hw_raw > 0 ? hw_raw : 1;
  if (requested == 0) return static_cast<int>(hw);
  if (requested > hw) {
    std::fprintf(stderr, "trms: %s %lld: this machine has %lld hardware threads; using %lld\n",
                 flag.c_str(), requested, hw, hw);
    return static_cast<int>(hw);
  }
  return static_cast<int>(requested);
}

int CheckCount(const std::string& flag, long long n, long long limit) {
  if (n < 0 || n > limit) {
    throw InputError(flag + " " + std::to_string(n) + ": must be in [0, " + std::to_string(limit) +
                     "]");
  }
  return static_cast<int>(n);
}

void AddScenarioInputs(const Scenario& s, OutputPlan* plan) {
  plan->Input("--scenario", s.source);
  plan->Input(s.source + " plant", s.plant_path);
  for (const Signal* group : {s.reference, s.disturbance}) {
    for (int i = 0; i < 2; ++i) {
      for (const SignalTerm& t : group[i].terms()) {
        if (t.type == SignalTermType::kCsv) plan->Input(s.source + " csv term", t.file);
      }
    }
  }
}

const char* const kMapHelp =
    "Columns of a .mat log: COLUMN=VARIABLE[:INDEX],... (INDEX 1-based; VARIABLE may be "
    "a struct field a.b, a struct-array element a.signals(2).values, or a Simulink "
    "\"Structure with time\"), e.g. t=tout,u_m=simin:2,u_t=simin:3,alpha_v=yout:1, or a YAML "
    "file of COLUMN: VARIABLE pairs. Default: the variables named like log columns";

std::string DescribeLogOrigin(const Log& log) {
  std::string s = "  read " + log.source + " (MAT v" + log.origin.version + "):";
  for (size_t i = 0; i < log.origin.variables.size(); ++i) {
    s += (i ? ", " : " ") + log.origin.variables[i].first + "=" + log.origin.variables[i].second;
  }
  return s + ", " + std::to_string(log.size()) + " rows";
}

}  // namespace trms::app

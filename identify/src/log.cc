#include "trms/log.h"

#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

#include "trms/errors.h"
#include "trms/io.h"
#include "log_columns.h"

namespace trms {

namespace {

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream ss(line);
  while (std::getline(ss, field, ',')) out.push_back(Trim(field));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

}  // namespace

namespace log_internal {

const char* RoleName(int r) {
  if (r == kT) return "t";
  if (r < kV0) return InputName(InputKind::kTorque, r - kU0);
  if (r < kX0) return InputName(InputKind::kVoltage, r - kV0);
  if (r < kD0) return StateName(r - kX0);
  return DisturbanceName(r - kD0);
}

int RoleOf(const std::string& name) {
  for (int r = 0; r < kNumRoles; ++r) {
    if (name == RoleName(r)) return r;
  }
  return -1;
}

std::string KnownColumns() {
  std::string s;
  for (int r = 0; r < kNumRoles; ++r) s += std::string(r ? "," : "") + RoleName(r);
  return s;
}

std::vector<int> CheckColumns(const std::vector<std::string>& names, const std::string& where,
                              const LogReadOptions& options, Log* log) {
  std::vector<int> roles;
  std::array<int, kNumRoles> seen;
  seen.fill(0);
  for (const std::string& name : names) {
    const int r = RoleOf(name);
    if (r < 0) {
      throw InputError(where + ": unknown column '" + Printable(name) + "' (known: " +
                       KnownColumns() + ")");
    }
    if (seen[r]++) throw InputError(where + ": duplicate column '" + Printable(name) + "'");
    roles.push_back(r);
  }
  // The input kind, by the columns' names.
  const bool torque = seen[kU0] || seen[kU0 + 1];
  const bool voltage = seen[kV0] || seen[kV0 + 1];
  if (torque && voltage) {
    std::string found;
    for (int r = kU0; r < kX0; ++r) {
      if (seen[r]) found += std::string(found.empty() ? "" : ", ") + RoleName(r);
    }
    throw InputError(where + ": both torque and voltage input columns (" + found +
                     "): a log has either tau_m,tau_t [N m] (a torque log) or u_m,u_t [V] "
                     "(a voltage log), not both");
  }
  if (!torque && !voltage) {
    throw InputError(where + ": no input column: expected tau_m,tau_t [N m] (a torque log) "
                     "or u_m,u_t [V] (a voltage log)");
  }
  log->input = voltage ? InputKind::kVoltage : InputKind::kTorque;
  const int u0 = voltage ? kV0 : kU0;
  std::string missing;
  for (int r : {static_cast<int>(kT), u0, u0 + 1}) {
    if (!seen[r]) missing += std::string(missing.empty() ? "" : ", ") + RoleName(r);
  }
  if (!missing.empty()) {
    throw InputError(where + ": missing required columns: " + missing +
                     (voltage ? " (a voltage log has t, u_m, u_t)" : ""));
  }
  if (seen[kD0] != seen[kD0 + 1]) {
    throw InputError(where + ": d_v and d_h go together (found only one of them)");
  }
  log->has_disturbance = seen[kD0] > 0;
  for (int i = 0; i < kNx; ++i) log->measured[i] = seen[kX0 + i] > 0;
  if (options.require_state && log->NumMeasured() == 0) {
    throw InputError(where + ": no state column (need at least one of " +
                     "alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t)");
  }
  return roles;
}

std::string ValueProblem(double v) {
  if (!std::isfinite(v)) return "is not finite";
  if (std::fabs(v) > kMaxLogMagnitude) {
    return "exceeds the limit |value| <= " + FormatDouble(kMaxLogMagnitude);
  }
  return "";
}

void Row::Set(int r, double v) {
  if (r == kT) t = v;
  else if (r < kV0) u(r - kU0) = v;
  else if (r < kX0) u(r - kV0) = v;
  else if (r < kD0) x(r - kX0) = v;
  else d(r - kD0) = v;
}

}  // namespace log_internal

using namespace log_internal;

int Log::NumMeasured() const {
  int n = 0;
  for (bool m : measured) n += m ? 1 : 0;
  return n;
}

std::array<bool, kNx> ParseStateColumns(const std::string& list, const std::string& field) {
  std::array<bool, kNx> cols{};
  for (const std::string& name : SplitCsv(list)) {
    int idx = -1;
    for (int i = 0; i < kNx; ++i) {
      if (name == StateName(i)) idx = i;
    }
    if (idx < 0) {
      throw InputError("`" + field + "`: unknown state column '" + Printable(name) +
                       "' (state columns: alpha_v,alpha_h,dalpha_v,dalpha_h,omega_m,omega_t)");
    }
    cols[idx] = true;
  }
  return cols;
}

Log ReadLog(const std::string& path, const LogReadOptions& options) {
  std::string text = ReadFile(path);
  // A UTF-8 byte-order mark (spreadsheets write one) is accepted, as in YAML.
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) text.erase(0, 3);
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  std::vector<int> roles;  // role of each column
  Log log;
  log.source = path;
  bool header_done = false;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    const std::vector<std::string> fields = SplitCsv(trimmed);
    const std::string where = path + ":" + std::to_string(lineno);
    if (!header_done) {
      roles = CheckColumns(fields, where, options, &log);
      header_done = true;
      continue;
    }
    if (fields.size() != roles.size()) {
      throw InputError(where + ": ragged row: " + std::to_string(fields.size()) +
                       " fields, the header has " + std::to_string(roles.size()));
    }
    Row row;
    for (size_t c = 0; c < fields.size(); ++c) {
      const std::string& f = fields[c];
      char* end = nullptr;
      const double v = std::strtod(f.c_str(), &end);
      if (f.empty() || *end != '\0') {
        throw InputError(where + ": column '" + RoleName(roles[c]) + "': '" + Printable(f) +
                         "' is not a number");
      }
      const std::string problem = ValueProblem(v);
      if (!problem.empty()) {
        throw InputError(where + ": column '" + RoleName(roles[c]) + "': value '" + Printable(f) +
                         "' " + problem);
      }
      row.Set(roles[c], v);
    }
    const double t = row.t;
    if (!log.t.empty() && !(t > log.t.back())) {
      throw InputError(where + ": time " + FormatDouble(t) + " s is not after the previous row's " +
                       FormatDouble(log.t.back()) + " s (time must increase strictly)");
    }
    log.t.push_back(t);
    log.u.push_back(row.u);
    log.x.push_back(row.x);
    if (log.has_disturbance) log.d.push_back(row.d);
  }
  if (!header_done) throw InputError(path + ": empty file (expected a header row)");
  if (log.size() < options.min_rows) {
    throw InputError(path + ": " + std::to_string(log.size()) + " data rows; at least " +
                     std::to_string(options.min_rows) + " needed");
  }
  return log;
}

void CheckLogInput(const Log& log, const Parameters& p, const std::string& params_source) {
  if (log.input == p.structure.input) return;
  const bool volts = log.input == InputKind::kVoltage;
  throw InputError(log.source + ": a " + InputKindName(log.input) + " log (input columns " +
                   (volts ? "u_m, u_t [V]" : "tau_m, tau_t [N m]") + "), but " + params_source +
                   " is a " + InputKindName(p.structure.input) + "-input model (" +
                   (volts ? "`input: torque`, inputs tau_m, tau_t [N m]"
                          : "`input: voltage`, inputs u_m, u_t [V]") +
                   "); give a parameter file with `input: " + InputKindName(log.input) + "`" +
                   (volts ? " and the actuator gains kum, kut" : "") + ", or a " +
                   InputKindName(p.structure.input) + " log");
}

void WriteLog(const std::string& path, const Log& log) {
  std::ostringstream out;
  out << "t," << InputName(log.input, 0) << "," << InputName(log.input, 1);
  for (int i = 0; i < kNx; ++i) {
    if (log.measured[i]) out << "," << StateName(i);
  }
  if (log.has_disturbance) out << ",d_v,d_h";
  out << "\n";
  char buf[64];
  for (size_t k = 0; k < log.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%.12g", log.t[k]);
    out << buf;
    for (int j = 0; j < kNu; ++j) {
      std::snprintf(buf, sizeof buf, ",%.10e", log.u[k](j));
      out << buf;
    }
    for (int i = 0; i < kNx; ++i) {
      if (!log.measured[i]) continue;
      std::snprintf(buf, sizeof buf, ",%.12e", log.x[k](i));
      out << buf;
    }
    if (log.has_disturbance) {
      for (int j = 0; j < kNd; ++j) {
        std::snprintf(buf, sizeof buf, ",%.10e", log.d[k](j));
        out << buf;
      }
    }
    out << "\n";
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace trms

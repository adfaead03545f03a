// The column rules of a log, shared by the CSV reader (log.cc) and the MAT
// reader (mat_log.cc): names, the input kind, required columns, values.
// Private to trms_identify.
#pragma once

#include <string>
#include <vector>

#include "trms/log.h"

namespace trms::log_internal {

// Column roles: t, the torque inputs, the voltage inputs, states, disturbances.
enum Role {
  kT = 0, kU0 = 1, kV0 = 1 + kNu, kX0 = 1 + 2 * kNu, kD0 = kX0 + kNx, kNumRoles = kD0 + kNd
};

const char* RoleName(int role);
int RoleOf(const std::string& name);  // -1 for an unknown name
std::string KnownColumns();           // "t,tau_m,...,d_h"

// Checks a log's column names (known, no duplicates, t and one input pair,
// d_v with d_h, a state column unless options say otherwise) and sets
// log->input, log->measured and log->has_disturbance. Returns the role of each
// name. Throws InputError prefixed with `where`.
std::vector<int> CheckColumns(const std::vector<std::string>& names, const std::string& where,
                              const LogReadOptions& options, Log* log);

// Why a value cannot be in a log ("is not finite", "exceeds ..."), or "".
std::string ValueProblem(double v);

// One row's values by role into a log row.
struct Row {
  double t = 0;
  InputVector u = InputVector::Zero();
  StateVector x = StateVector::Zero();
  DisturbanceVector d = DisturbanceVector::Zero();
  void Set(int role, double v);
};

}  // namespace trms::log_internal

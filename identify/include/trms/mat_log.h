// Logs in MATLAB's MAT files (v5 and v7.3, read and written through libmatio),
// e.g. what Simulink's To Workspace blocks save. The log is the same `Log` as
// a CSV log's (trms/log.h); log.origin names what was read.
//
// Variables. A log column comes from a variable path and a column:
//   tout                     a vector variable (N x 1 or 1 x N)
//   simin:2                  column 2 (1-based) of an N x m matrix
//   run.alpha_v              a field of a struct (nested fields with dots)
//   yout.signals(2).values   an element of a struct array (1-based)
//   yout                     a Simulink "Structure with time": its signals'
//                            values side by side (yout.signals.values, or the
//                            columns of yout.signals(1).values, (2), ...)
// Numeric classes (double, single, integers, logical) are read as double;
// complex, sparse, cell, char and rank > 2 variables are refused.
//
// Mapping. MatColumnMap maps log columns (t, tau_m, u_m, alpha_v, ...; as the
// CSV header) to sources, from "t=tout,alpha_v=yout:1,u_m=simin:2" or a YAML
// file of the same pairs ({t: tout, u_m: "simin:2"}). Without a mapping the
// columns are the file's variables named like log columns; else, when the
// file holds one struct variable, its fields so named (`time` also for t);
// else an InputError lists the variables found (names, sizes, classes).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "trms/log.h"

namespace trms {

struct MatColumnSource {
  std::string variable;  // path as above
  int column = 0;        // 1-based; 0: the variable has one column
};
using MatColumnMap = std::vector<std::pair<std::string, MatColumnSource>>;  // in given order

// Parses "COLUMN=VARIABLE[:INDEX],..." or, when `spec` has no '=', the YAML
// file it names. Throws InputError naming `map` (the option) and the item.
MatColumnMap ParseMatColumnMap(const std::string& spec);

// True when the path ends in .mat (any case).
bool IsMatPath(const std::string& path);

// Reads a log from a MAT file; the rules of ReadLog apply to the columns
// (required columns, input kind, finite values, strictly increasing time).
// Throws InputError naming the file, the variable and the column for an
// unknown variable, an index out of range, a length mismatch, NaN/Inf (with
// its row), an unreadable or non-MAT file.
Log ReadMatLog(const std::string& path, const MatColumnMap& map,
               const LogReadOptions& options = LogReadOptions());

// ReadMatLog for a .mat path, else ReadLog; a non-empty map with a CSV file
// is an InputError.
Log ReadAnyLog(const std::string& path, const MatColumnMap& map,
               const LogReadOptions& options = LogReadOptions());

enum class MatVersion { kV5, kV73 };
// "5" or "7.3".
const char* MatVersionName(MatVersion v);
// Parses "5" / "7.3"; throws InputError naming `field`.
MatVersion ParseMatVersion(const std::string& text, const std::string& field = "mat_version");

// Writes the log's columns (those WriteLog writes) as N x 1 double variables
// named as the CSV columns, atomically (WriteFileAtomically's semantics).
void WriteMatLog(const std::string& path, const Log& log, MatVersion version = MatVersion::kV5);

// WriteMatLog (v5) for a .mat path, else WriteLog.
void WriteAnyLog(const std::string& path, const Log& log, MatVersion version = MatVersion::kV5);

}  // namespace trms

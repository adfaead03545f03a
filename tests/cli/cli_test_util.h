// Runs the trms executable (TRMS_BINARY) as a user would, capturing its exit
// code, stdout and stderr.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "../identify/test_util.h"

namespace trms::testing {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// `args` is appended to the binary's path as given (shell syntax).
inline CliResult RunTrms(const std::string& args, const TempDir& dir) {
  const std::string out = dir.File(".stdout"), err = dir.File(".stderr");
  const std::string cmd = std::string(TRMS_BINARY) + " " + args + " >" + out + " 2>" + err +
                          " </dev/null";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

// The shipped Table I model and default controller.
inline std::string Table1Path() { return SourcePath("data/params/table1.yaml"); }
inline std::string DefaultControllerPath() { return SourcePath("data/controllers/default.yaml"); }

// 8 s of sine references from hover, no disturbance: ~20 ms per closed loop.
constexpr const char* kShortScenario =
    "name: short\nduration: 8\nx0: hover\ntransient: 2\n"
    "reference:\n  alpha_v: [{type: sine, amplitude: 0.2, period: 8}]\n"
    "  alpha_h: [{type: sine, amplitude: 0.3, period: 10}]\n"
    "disturbance:\n  d_v: [{type: constant, value: 0}]\n  d_h: [{type: constant, value: 0}]\n";

// Number of lines in a string (a trailing newline does not count as a line).
inline int CountLines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  if (!s.empty() && s.back() != '\n') ++n;
  return n;
}

}  // namespace trms::testing

// Small parsing helpers shared by the subcommands.
#pragma once

#include <exception>
#include <ostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "trms/log.h"
#include "trms/model.h"
#include "trms/output_policy.h"
#include "trms/scenario.h"

namespace trms::app {

// "a,b,c" -> numbers; throws InputError naming the flag and the bad field.
std::vector<double> ParseNumberList(const std::string& flag, const std::string& text);

// Six comma-separated numbers -> a state; throws InputError.
StateVector ParseState(const std::string& flag, const std::string& text);

// The libraries name an option in their messages by its field in backquotes
// (`budget`, `noise_sigma`); the CLI names it by its flag. Replaces every
// backquoted field that is a flag of the CLI by the flag (--budget, --noise);
// the rest of the message is unchanged.
std::string WithFlagNames(const std::string& message);

// The one line the CLI prints for an error (after "trms: error: ").
std::string ErrorMessage(const std::exception& e);

// printf into a stream (the subcommands write their stdout summary to the
// stream they are given: std::cout, or the pipeline's stage log).
[[gnu::format(printf, 2, 3)]] void Print(std::ostream& out, const char* format, ...);

// Replaces the extension of `path` (".csv") with `ext` (".png").
std::string ReplaceExtension(const std::string& path, const std::string& ext);

// A --threads value: negative is an error (InputError naming the flag); 0
// means every core; more than the hardware has is clamped to it, saying so on
// stderr (more threads than cores only cost memory and time).
int ClampThreads(const std::string& flag, long long requested);

// A --monte-carlo style count: 0 <= n <= limit, else InputError naming the
// flag and the limit.
int CheckCount(const std::string& flag, long long n, long long limit);

// Validates a --seed: a decimal integer in [0, 2^64) (CLI11 alone would turn
// -1 or 2^64 into 2^64 - 1 silently).
CLI::Validator SeedValidator();

// The largest --monte-carlo N (plants drawn): README "Exit codes and outputs".
constexpr long long kMaxMonteCarlo = 100000;

// Adds a scenario's file and every file it refers to (plant, csv terms) to
// the inputs of `plan`, so no output can replace them.
void AddScenarioInputs(const Scenario& s, OutputPlan* plan);

// The help text of --map (identify, simulate, validate).
extern const char* const kMapHelp;

// "  read run.mat (MAT v7.3): t=tout, u_m=simin:1, ..." for a log read from
// a MAT file.
std::string DescribeLogOrigin(const Log& log);

}  // namespace trms::app

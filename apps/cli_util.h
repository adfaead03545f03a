// Small parsing helpers shared by the subcommands.
#pragma once

#include <exception>
#include <ostream>
#include <string>
#include <vector>

#include "trms/model.h"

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

}  // namespace trms::app

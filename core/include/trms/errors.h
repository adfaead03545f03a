// The three kinds of error of the project's style, kept apart:
//  1. broken invariants inside the code  -> TRMS_DEMAND (aborts with file:line);
//  2. bad input from a user              -> trms::InputError (names file, line, field, value);
//  3. expected numerical outcomes        -> status enums in result structs (not here).
#pragma once

#include <stdexcept>
#include <string>

namespace trms {

// Bad input from a user: a file, a flag or a value. The message is one line
// that names where (file:line, key) and what (the value, what is accepted).
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

[[noreturn]] void AbortWithMessage(const char* condition, const char* file, int line,
                                   const std::string& message);

}  // namespace trms

// Always-on invariant check (Drake's DRAKE_DEMAND): a failure is a bug in trms.
#define TRMS_DEMAND(condition)                                             \
  do {                                                                     \
    if (!(condition)) ::trms::AbortWithMessage(#condition, __FILE__, __LINE__, ""); \
  } while (0)
#define TRMS_DEMAND_MSG(condition, message)                                      \
  do {                                                                           \
    if (!(condition)) ::trms::AbortWithMessage(#condition, __FILE__, __LINE__, (message)); \
  } while (0)

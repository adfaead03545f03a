// Small file helpers shared by every reader and writer.
#pragma once

#include <cstddef>
#include <string>

namespace trms {

// Writes `content` to `path` atomically: a temporary file in the same folder,
// flushed, then renamed over `path`. Either the whole new file is there or the
// old state is untouched. A symlink is followed (the link stays), an existing
// file keeps its mode, a special file (pipe, device) is refused. With an open
// OutputTransaction (output_policy.h) the rename waits for its Commit().
// Throws InputError when the folder is not writable.
void WriteFileAtomically(const std::string& path, const std::string& content);

// Moves a finished temporary file `tmp` (in `path`'s folder) over `path`, or
// stages it in the open OutputTransaction. Throws InputError.
void CommitTemporaryFile(const std::string& tmp, const std::string& path);

// The largest input file any reader accepts (also bounds reading a pipe or
// a device such as /dev/zero).
constexpr size_t kMaxInputFileBytes = size_t{256} << 20;  // 256 MiB

// Reads a whole file (at most kMaxInputFileBytes); throws InputError naming the
// path when it cannot.
std::string ReadFile(const std::string& path);

// The deepest nesting of brackets ([ and {) any JSON or YAML reader accepts:
// the parsers recurse, and 100 000 brackets overflowed the stack.
constexpr int kMaxNestingDepth = 64;

// Throws InputError naming source:line when `text` nests brackets deeper
// than `max_depth` (strings and, with `yaml`, comments and quoted scalars
// skipped).
void CheckNestingDepth(const std::string& text, const std::string& source, bool yaml,
                       int max_depth = kMaxNestingDepth);

// `text` safe to echo in a message: control bytes escaped (\x1b), cut after
// `max_chars` characters with the total length.
std::string Printable(const std::string& text, size_t max_chars = 80);

// Creates a directory and its parents (no error if it exists); throws InputError.
void MakeDirectories(const std::string& path);

// A time for messages: 6 significant digits ("0.35", not "0.35000000000000003").
std::string FormatTime(double t);

// Formats a double with enough digits to round-trip (%.17g), or "nan"/"inf".
std::string FormatDouble(double v);

}  // namespace trms

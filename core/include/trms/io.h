// Small file helpers shared by every reader and writer.
#pragma once

#include <string>

namespace trms {

// Writes `content` to `path` atomically: a temporary file in the same folder,
// flushed, then renamed over `path`. Either the whole new file is there or the
// old state is untouched. Throws InputError when the folder is not writable.
void WriteFileAtomically(const std::string& path, const std::string& content);

// Reads a whole file; throws InputError naming the path when it cannot.
std::string ReadFile(const std::string& path);

// Creates a directory and its parents (no error if it exists); throws InputError.
void MakeDirectories(const std::string& path);

// Formats a double with enough digits to round-trip (%.17g), or "nan"/"inf".
std::string FormatDouble(double v);

}  // namespace trms

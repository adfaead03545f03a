#include "trms/io.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

#include "trms/errors.h"
#include "trms/output_policy.h"

namespace trms {

void AbortWithMessage(const char* condition, const char* file, int line,
                      const std::string& message) {
  std::fprintf(stderr, "trms: internal error: %s:%d: TRMS_DEMAND(%s) failed%s%s\n", file, line,
               condition, message.empty() ? "" : ": ", message.c_str());
  std::abort();
}

namespace {
// Permissions for a new file: what open(2) would give (0666 minus the umask).
mode_t NewFileMode() {
  static const mode_t mode = [] {
    const mode_t mask = ::umask(022);
    ::umask(mask);
    return static_cast<mode_t>(0666 & ~mask);
  }();
  return mode;
}
}  // namespace

void WriteFileAtomically(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  // A symlink is followed: its target is replaced and the link stays.
  const std::string resolved = ResolveOutputPath(path);
  const fs::path target(resolved);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  struct stat existing {};
  const bool exists = ::stat(resolved.c_str(), &existing) == 0;
  if (exists && !S_ISREG(existing.st_mode)) {
    throw InputError(path + ": not a regular file (a folder, pipe or device): refusing to replace it");
  }
  std::string tmpl = (dir / ("." + target.filename().string() + ".tmpXXXXXX")).string();
  const int fd = mkstemp(tmpl.data());
  if (fd < 0) {
    throw InputError(path + ": cannot write (folder '" + dir.string() +
                     "'): " + std::strerror(errno));
  }
  const char* p = content.data();
  size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmpl.c_str());
      throw InputError(path + ": write failed: " + why);
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  // mkstemp creates 0600: keep the replaced file's mode, else the usual one.
  ::fchmod(fd, exists ? (existing.st_mode & 07777) : NewFileMode());
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmpl.c_str());
    throw InputError(path + ": write failed: " + why);
  }
  CommitTemporaryFile(tmpl, resolved);
}

void CommitTemporaryFile(const std::string& tmp, const std::string& path) {
  const std::string resolved = ResolveOutputPath(path);
  if (output_internal::StageIfOpen(tmp, resolved)) return;
  if (std::rename(tmp.c_str(), resolved.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw InputError(path + ": cannot replace: " + why);
  }
}

std::string ReadFile(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path + ": is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open: " + std::strerror(errno));
  // Bounded: /dev/zero or a pipe would otherwise be read until memory runs out.
  std::string out;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    out.append(buf, static_cast<size_t>(in.gcount()));
    if (out.size() > kMaxInputFileBytes) {
      throw InputError(path + ": larger than the limit of " +
                       std::to_string(kMaxInputFileBytes >> 20) + " MiB for an input file");
    }
  }
  if (in.bad()) throw InputError(path + ": read failed");
  return out;
}

void MakeDirectories(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw InputError(path + ": cannot create folder: " + ec.message());
}

std::string FormatTime(double t) {
  if (!std::isfinite(t)) return FormatDouble(t);
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", t);
  return buf;
}

std::string FormatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  // Prefer the shortest form that round-trips.
  for (int prec = 6; prec < 17; ++prec) {
    char shortbuf[40];
    std::snprintf(shortbuf, sizeof shortbuf, "%.*g", prec, v);
    if (std::strtod(shortbuf, nullptr) == v) return shortbuf;
  }
  return buf;
}

}  // namespace trms

namespace trms {

void CheckNestingDepth(const std::string& text, const std::string& source, bool yaml,
                       int max_depth) {
  int depth = 0, line = 1;
  char quote = 0;
  bool comment = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      comment = false;
      if (yaml && quote == '\'') continue;
      continue;
    }
    if (comment) continue;
    if (quote) {
      if (c == '\\' && quote == '"') {
        ++i;
      } else if (c == quote) {
        quote = 0;
      }
      continue;
    }
    if (c == '"' || (yaml && c == '\'')) {
      quote = c;
    } else if (yaml && c == '#' && (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t')) {
      comment = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth) {
        throw InputError(source + ":" + std::to_string(line) + ": nesting deeper than " +
                         std::to_string(max_depth) + " levels of [ and {");
      }
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

std::string Printable(const std::string& text, size_t max_chars) {
  std::string out;
  size_t i = 0;
  for (; i < text.size() && out.size() < max_chars; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else if (c >= 0x80) {
      out += static_cast<char>(c);  // UTF-8 bytes pass (names with accents)
    } else {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\x%02x", c);
      out += esc;
    }
  }
  if (i < text.size()) out += "...(" + std::to_string(text.size()) + " bytes)";
  return out;
}

}  // namespace trms

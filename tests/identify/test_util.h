// Helpers shared by the tests: temporary folders and files.
#pragma once

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace trms::testing {

// A fresh temporary folder, removed at the end of the scope.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("trms_test_" + std::to_string(rd()) + "_" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  std::string Write(const std::string& name, const std::string& content) const {
    const std::string p = File(name);
    std::ofstream(p) << content;
    return p;
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// The sanitizer build (scripts/sanitize.sh: ASan + UBSan + fuzzer coverage)
// runs an identification 25-35x slower than Release. The heaviest tests fit
// shorter logs there: the same code paths and the same thresholds; the Release
// suite runs them at full length.
#if defined(TRMS_SANITIZED_TESTS)
inline constexpr bool kSanitizedBuild = true;
#else
inline constexpr bool kSanitizedBuild = false;
#endif
inline double LogSeconds(double release, double sanitized) {
  return kSanitizedBuild ? sanitized : release;
}

inline std::string SourcePath(const std::string& rel) { return std::string(TRMS_SOURCE_DIR) + "/" + rel; }

}  // namespace trms::testing

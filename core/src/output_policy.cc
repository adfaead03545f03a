#include "trms/output_policy.h"

#include <fcntl.h>
#include <stdio.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>

#include "trms/errors.h"
#include "trms/io.h"

namespace trms {

namespace fs = std::filesystem;

namespace {

std::string FileKind(const struct stat& st) {
  if (S_ISDIR(st.st_mode)) return "a folder";
  if (S_ISFIFO(st.st_mode)) return "a named pipe";
  if (S_ISCHR(st.st_mode)) return "a character device";
  if (S_ISBLK(st.st_mode)) return "a block device";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  return "not a regular file";
}

std::string Normalised(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) p = fs::absolute(path).lexically_normal();
  return p.string();
}

// Same file: device and inode when both exist, else the normalised paths.
bool SameFile(const std::string& a, const std::string& b) {
  struct stat sa {}, sb {};
  const bool ea = ::stat(a.c_str(), &sa) == 0, eb = ::stat(b.c_str(), &sb) == 0;
  if (ea && eb) return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  if (ea != eb) return false;
  return Normalised(ResolveOutputPath(a)) == Normalised(ResolveOutputPath(b));
}

// True when `inner` (a file) lies inside folder `dir`, at any depth.
bool Inside(const std::string& inner, const std::string& dir) {
  const std::string d = Normalised(dir), f = Normalised(inner);
  return f.size() > d.size() && f.compare(0, d.size(), d) == 0 &&
         (d.back() == '/' || f[d.size()] == '/');
}

std::string ParentOf(const std::string& path) {
  const fs::path p(path);
  return p.has_parent_path() ? p.parent_path().string() : std::string(".");
}

void RequireWritableFolder(const std::string& flag, const std::string& path,
                           const std::string& dir) {
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) {
    throw InputError(flag + " " + path + ": folder '" + dir + "' does not exist");
  }
  if (!S_ISDIR(st.st_mode)) {
    throw InputError(flag + " " + path + ": '" + dir + "' is not a folder");
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) {
    throw InputError(flag + " " + path + ": folder '" + dir + "' is not writable");
  }
}

// The nearest existing ancestor of a folder that would be created.
std::string ExistingAncestor(const std::string& path) {
  fs::path p = fs::absolute(path).lexically_normal();
  std::error_code ec;
  while (!p.empty() && !fs::exists(p, ec) && p != p.root_path()) p = p.parent_path();
  return p.string();
}

}  // namespace

std::string ResolveOutputPath(const std::string& path) {
  fs::path p(path);
  std::error_code ec;
  for (int hop = 0; hop < 40 && fs::is_symlink(fs::symlink_status(p, ec)); ++hop) {
    const fs::path t = fs::read_symlink(p, ec);
    if (ec) break;
    p = t.is_absolute() ? t : (p.parent_path() / t);
  }
  return p.string();
}

void OutputPlan::Input(const std::string& flag, const std::string& path) {
  if (!path.empty()) inputs_.push_back({flag, path});
}
void OutputPlan::File(const std::string& flag, const std::string& path) {
  if (!path.empty()) files_.push_back({flag, path});
}
void OutputPlan::Folder(const std::string& flag, const std::string& path) {
  if (!path.empty()) folders_.push_back({flag, path});
}
void OutputPlan::WholeFolder(const std::string& flag, const std::string& path) {
  if (!path.empty()) whole_folders_.push_back({flag, path});
}

void OutputPlan::Check() const {
  for (size_t i = 0; i < files_.size(); ++i) {
    const Entry& o = files_[i];
    const std::string target = ResolveOutputPath(o.path);
    struct stat st {};
    if (::stat(target.c_str(), &st) == 0) {
      if (!S_ISREG(st.st_mode)) {
        throw InputError(o.flag + " " + o.path + ": is " + FileKind(st) +
                         ", not a regular file: refusing to replace it");
      }
    }
    RequireWritableFolder(o.flag, o.path, ParentOf(target));
    for (const Entry& in : inputs_) {
      if (SameFile(o.path, in.path)) {
        throw InputError(o.flag + " " + o.path + " is also the input " + in.flag + " " + in.path +
                         ": refusing to overwrite an input");
      }
    }
    for (size_t k = 0; k < i; ++k) {
      if (SameFile(o.path, files_[k].path)) {
        throw InputError(o.flag + " " + o.path + " is also " + files_[k].flag + " " +
                         files_[k].path + ": two outputs cannot share a file");
      }
    }
    for (const Entry& d : whole_folders_) {
      if (Inside(o.path, d.path) || SameFile(o.path, d.path)) {
        throw InputError(o.flag + " " + o.path + " is inside the output folder " + d.flag + " " +
                         d.path);
      }
    }
  }
  auto check_folder = [&](const Entry& d, bool whole) {
    struct stat st {};
    if (::stat(d.path.c_str(), &st) == 0) {
      if (!S_ISDIR(st.st_mode)) {
        throw InputError(d.flag + " " + d.path + ": is " + FileKind(st) + ", expected a folder");
      }
      if (::access(d.path.c_str(), W_OK | X_OK) != 0) {
        throw InputError(d.flag + " " + d.path + ": folder is not writable");
      }
    } else {
      const std::string anc = ExistingAncestor(d.path);
      if (!fs::is_directory(anc) || ::access(anc.c_str(), W_OK | X_OK) != 0) {
        throw InputError(d.flag + " " + d.path + ": cannot create it ('" + anc +
                         "' is not a writable folder)");
      }
    }
    if (whole) {
      // Its parent receives the temporary sibling and the lock.
      const std::string parent = ParentOf(fs::absolute(d.path).lexically_normal().string());
      if (fs::exists(parent) && ::access(parent.c_str(), W_OK | X_OK) != 0) {
        throw InputError(d.flag + " " + d.path + ": its folder '" + parent + "' is not writable");
      }
    }
    for (const Entry& in : inputs_) {
      if (SameFile(d.path, in.path)) {
        throw InputError(d.flag + " " + d.path + " is also the input " + in.flag + " " + in.path);
      }
      const bool holds = whole ? Inside(in.path, d.path)
                               : Normalised(ParentOf(in.path)) == Normalised(d.path);
      if (holds) {
        throw InputError(d.flag + " " + d.path + " holds the input " + in.flag + " " + in.path +
                         ": choose another output folder");
      }
    }
    for (const Entry& o : files_) {
      if (SameFile(o.path, d.path)) {
        throw InputError(d.flag + " " + d.path + " is also the output " + o.flag + " " + o.path);
      }
    }
  };
  for (const Entry& d : folders_) check_folder(d, false);
  for (const Entry& d : whole_folders_) check_folder(d, true);
}

// --- Staged writes -------------------------------------------------------------

namespace {
struct Staging {
  std::mutex mutex;
  bool open = false;
  std::map<std::string, std::string> tmp_of_target;  // resolved target -> temporary file
};
Staging& TheStaging() {
  static Staging s;
  return s;
}
}  // namespace

namespace output_internal {
bool StageIfOpen(const std::string& tmp, const std::string& target) {
  Staging& s = TheStaging();
  std::lock_guard<std::mutex> lock(s.mutex);
  if (!s.open) return false;
  auto it = s.tmp_of_target.find(target);
  if (it != s.tmp_of_target.end()) {
    if (it->second != tmp) ::unlink(it->second.c_str());  // written twice: the last wins
    it->second = tmp;
  } else {
    s.tmp_of_target.emplace(target, tmp);
  }
  return true;
}

std::string StagedPath(const std::string& path) {
  Staging& s = TheStaging();
  std::lock_guard<std::mutex> lock(s.mutex);
  if (!s.open) return path;
  auto it = s.tmp_of_target.find(ResolveOutputPath(path));
  return it == s.tmp_of_target.end() ? path : it->second;
}
}  // namespace output_internal

OutputTransaction::OutputTransaction() {
  Staging& s = TheStaging();
  std::lock_guard<std::mutex> lock(s.mutex);
  TRMS_DEMAND_MSG(!s.open, "one output transaction at a time");
  s.open = true;
  s.tmp_of_target.clear();
}

OutputTransaction::~OutputTransaction() {
  Staging& s = TheStaging();
  std::lock_guard<std::mutex> lock(s.mutex);
  for (const auto& [target, tmp] : s.tmp_of_target) ::unlink(tmp.c_str());
  s.tmp_of_target.clear();
  s.open = false;
}

void OutputTransaction::Commit() {
  Staging& s = TheStaging();
  std::lock_guard<std::mutex> lock(s.mutex);
  std::string failure;
  for (auto it = s.tmp_of_target.begin(); it != s.tmp_of_target.end();) {
    if (std::rename(it->second.c_str(), it->first.c_str()) != 0) {
      if (failure.empty()) failure = it->first + ": cannot replace: " + std::strerror(errno);
      ++it;
    } else {
      it = s.tmp_of_target.erase(it);
    }
  }
  if (!failure.empty()) throw InputError(failure);
}

// --- Output folders ------------------------------------------------------------

namespace {
const char* const kMarker = ".trms-output";

bool FolderIsOurs(const fs::path& dir, const std::string& signature) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return true;
  if (fs::exists(dir / kMarker, ec) || fs::exists(dir / signature, ec)) return true;
  return fs::is_empty(dir, ec);
}

bool ProcessAlive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

// Temporaries of earlier runs that were killed (we hold the lock: no other
// run is writing them).
void RemoveStaleTemporaries(const fs::path& parent, const std::string& name) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(parent, ec)) {
    const std::string f = e.path().filename().string();
    for (const std::string& prefix : {"." + name + ".tmp-", "." + name + ".old-"}) {
      if (f.compare(0, prefix.size(), prefix) != 0) continue;
      const long pid = std::atol(f.c_str() + prefix.size());
      if (pid == static_cast<long>(::getpid()) || ProcessAlive(pid)) continue;
      fs::remove_all(e.path(), ec);
    }
  }
}
}  // namespace

OutputFolder::OutputFolder(const std::string& flag, const std::string& path,
                           const std::string& kind, const std::string& signature) {
  const fs::path target = fs::absolute(path).lexically_normal();
  fs::path t = target;
  if (t.filename().empty()) t = t.parent_path();  // "out/" -> "out"
  target_ = t.string();
  const fs::path parent = t.parent_path();
  const std::string name = t.filename().string();
  MakeDirectories(parent.string());
  std::error_code ec;
  if (fs::exists(t, ec) && !fs::is_directory(t, ec)) {
    throw InputError(flag + " " + path + ": exists and is not a folder");
  }
  if (!FolderIsOurs(t, signature)) {
    throw InputError(flag + " " + path + ": folder exists and holds files trms " + kind +
                     " did not write (no " + signature + "): refusing to replace it; give a new "
                     "or empty folder");
  }
  lock_path_ = (parent / ("." + name + ".lock")).string();
  lock_fd_ = ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) {
    throw InputError(flag + " " + path + ": cannot create the lock file " + lock_path_ + ": " +
                     std::strerror(errno));
  }
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw InputError(flag + " " + path + ": another trms run is writing this folder (lock " +
                     lock_path_ + ")");
  }
  RemoveStaleTemporaries(parent, name);
  staging_ = (parent / ("." + name + ".tmp-" + std::to_string(::getpid()))).string();
  fs::remove_all(staging_, ec);
  MakeDirectories(staging_);
  WriteFileAtomically((fs::path(staging_) / kMarker).string(), "written by trms " + kind + "\n");
}

OutputFolder::~OutputFolder() {
  std::error_code ec;
  if (!committed_ && !staging_.empty()) fs::remove_all(staging_, ec);
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void OutputFolder::Commit() {
  std::error_code ec;
  if (!fs::exists(target_, ec)) {
    if (std::rename(staging_.c_str(), target_.c_str()) != 0) {
      throw InputError(target_ + ": cannot move the new folder in place: " + std::strerror(errno));
    }
    committed_ = true;
    return;
  }
  // Atomic swap: the target's name always denotes a complete folder.
  if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
    committed_ = true;
    fs::remove_all(staging_, ec);  // now the previous content
    return;
  }
  // A file system without RENAME_EXCHANGE: old aside, new in, old removed.
  const fs::path t(target_);
  const std::string old =
      (t.parent_path() / ("." + t.filename().string() + ".old-" + std::to_string(::getpid())))
          .string();
  fs::remove_all(old, ec);
  if (std::rename(target_.c_str(), old.c_str()) != 0) {
    throw InputError(target_ + ": cannot replace: " + std::strerror(errno));
  }
  if (std::rename(staging_.c_str(), target_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::rename(old.c_str(), target_.c_str());
    throw InputError(target_ + ": cannot move the new folder in place: " + why);
  }
  committed_ = true;
  fs::remove_all(old, ec);
}

}  // namespace trms

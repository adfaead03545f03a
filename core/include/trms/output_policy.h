// The one output policy of every trms command (README "Exit codes and
// outputs"):
//
//  1. OutputPlan: every output path is resolved and checked before any work.
//     An output equal to an input (same device and inode when the file exists,
//     else the same normalised path) or to another output, a special file
//     (fifo, device, folder), a missing or unwritable folder is refused with
//     InputError (exit 2) and nothing is written.
//  2. OutputTransaction: while one is open, WriteFileAtomically (and the PNG of
//     RenderFigure) writes a temporary file in the target's folder and only
//     records it; Commit() renames every staged file into place, so a command
//     writes all of its outputs or none. An existing file keeps its mode, and a
//     symlink is followed to its target (the link stays a link).
//  3. OutputFolder: a folder written as a whole (validate --out, pipeline
//     --out). A lock file refuses a second concurrent run into it (exit 2); the
//     run writes into a fresh temporary sibling, which Commit() swaps in
//     atomically (renameat2 RENAME_EXCHANGE), so an interrupted or failed run
//     leaves the previous folder intact and a rerun leaves no stale files.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace trms {

class OutputPlan {
 public:
  // A file the command reads (flag for messages, e.g. "--model").
  void Input(const std::string& flag, const std::string& path);
  // An output file (empty paths are ignored: optional outputs).
  void File(const std::string& flag, const std::string& path);
  // An output folder of files (plots): created if missing; it must not hold an
  // input file.
  void Folder(const std::string& flag, const std::string& path);
  // An output folder written as a whole (OutputFolder): it must not be, nor
  // hold, an input.
  void WholeFolder(const std::string& flag, const std::string& path);
  // Checks every rule above; throws InputError naming the flag(s) and path(s).
  void Check() const;

 private:
  struct Entry {
    std::string flag, path;
  };
  std::vector<Entry> inputs_, files_, folders_, whole_folders_;
};

// Path of `path` after following symlinks (also dangling ones) to the file
// that a write would replace.
std::string ResolveOutputPath(const std::string& path);

class OutputTransaction {
 public:
  OutputTransaction();
  ~OutputTransaction();  // without Commit(): removes every staged file
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;
  // Renames every staged file into place; throws InputError on failure.
  void Commit();
};

namespace output_internal {
// Called by WriteFileAtomically/RenderFigure: with an open transaction records
// tmp -> target and returns true; else returns false (the caller renames).
bool StageIfOpen(const std::string& tmp, const std::string& target);
// The temporary file holding the staged content of `path`, or `path` itself
// (readers of files this run wrote, e.g. gnuplot reading a staged CSV).
std::string StagedPath(const std::string& path);
}  // namespace output_internal

class OutputFolder {
 public:
  // `kind` names the command ("validate"); `signature` is a file a previous
  // run of that command leaves in the folder (e.g. "report.json"): an existing
  // non-empty folder without it (nor trms's marker) is refused, so --out never
  // swaps away a folder of someone else's files. Throws InputError (exit 2)
  // when another run holds the folder's lock.
  OutputFolder(const std::string& flag, const std::string& path, const std::string& kind,
               const std::string& signature);
  ~OutputFolder();  // without Commit(): removes the temporary folder
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  // The fresh folder this run writes into.
  const std::string& staging() const { return staging_; }
  const std::string& target() const { return target_; }
  // Swaps the staging folder in place of the target; the previous content is
  // removed. Throws InputError on failure (the previous folder stays).
  void Commit();

 private:
  std::string target_, staging_, lock_path_;
  int lock_fd_ = -1;
  bool committed_ = false;
};

}  // namespace trms

// Atomic file output: nothing half-written is ever left at the destination.
//
// WriteFileAtomic calls `write` with a temporary path in the destination's folder
// (so the final rename never crosses a filesystem), then renames it over the
// destination. If `write` throws, the temporary file is removed and the
// destination is untouched. A destination that is an existing directory is an
// InputError.
//
// Interrupts: every temporary (WriteFileAtomic's files, and staging folders held
// by an InterruptCleanup) is in a registry of in-flight temporaries. On SIGINT,
// SIGTERM or SIGHUP a signal handler removes them (async-signal-safe: unlink,
// and openat/getdents64/unlinkat for folders) and re-raises the signal, so the
// process ends as killed by it (a shell shows exit code 130 for SIGINT, 143 for
// SIGTERM). The handlers are installed with the first registration, only for
// signals whose disposition is still the default. SIGKILL cannot be caught:
// after it, temporaries stay (docs/limits.md).
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string_view>
#include <vector>

namespace rayspace::io {

void WriteFileAtomic(const std::filesystem::path& destination,
                     const std::function<void(const std::filesystem::path& temporary)>& write);

// Writes `contents` to `destination` atomically.
void WriteTextFileAtomic(const std::filesystem::path& destination, std::string_view contents);

// Creates `directory` (and parents) or throws InputError naming it.
void EnsureDirectory(const std::filesystem::path& directory);

// What a command accepts as its output folder (-o DIR), checked before any work.
enum class ExistingOutput {
  kMustBeEmpty,  // new, or an empty directory (any directory with `force`)
  kWritable,     // new, or a writable directory (the command adds its own names)
};
// Throws InputError "-o DIR: ..." if `directory` is empty (no name given), exists
// and is not a directory, or breaks `policy` (a non-empty directory without
// `force`: "directory is not empty", with "use --force" when `force_option`
// names one; a directory that is not writable).
void CheckOutputDirectory(const std::filesystem::path& directory, ExistingOutput policy,
                          bool force = false, std::string_view force_option = "");

// Registers `path` (a file, or a folder removed with everything in it) for
// removal if the process is interrupted while this object lives. Destruction
// unregisters without removing: commit (rename) or clean up before that.
// Register before creating the path, so that it never exists unregistered.
class InterruptCleanup {
 public:
  enum class Kind { kFile, kTree };
  InterruptCleanup(const std::filesystem::path& path, Kind kind);
  ~InterruptCleanup();
  InterruptCleanup(const InterruptCleanup&) = delete;
  InterruptCleanup& operator=(const InterruptCleanup&) = delete;

 private:
  int slot_;  // -1: the registry was full (the path is then not cleaned up)
};

// A folder this run creates for its outputs. If `directory` (or a parent) does
// not exist yet, the topmost missing folder is created, registered for removal on
// an interrupt, and removed with everything in it on destruction unless Commit()
// was called: a failed or interrupted run leaves no folder behind. A folder that
// already existed is used as it is and never removed.
class OwnedDirectory {
 public:
  explicit OwnedDirectory(const std::filesystem::path& directory);
  ~OwnedDirectory();
  OwnedDirectory(const OwnedDirectory&) = delete;
  OwnedDirectory& operator=(const OwnedDirectory&) = delete;
  void Commit();

 private:
  std::filesystem::path created_;  // empty: nothing created here
  std::unique_ptr<InterruptCleanup> cleanup_;
};

// Outputs of one command that appear together or not at all. Staged(d) returns
// the temporary path beside `d` to write it to (registered for interrupt
// cleanup; keeps d's extension for writers that pick the format from it).
// Commit() renames every temporary over its destination; destruction before
// that removes them, leaving every destination as it was.
class OutputGroup {
 public:
  OutputGroup() = default;
  ~OutputGroup();
  OutputGroup(const OutputGroup&) = delete;
  OutputGroup& operator=(const OutputGroup&) = delete;
  std::filesystem::path Staged(const std::filesystem::path& destination);
  void Commit();

 private:
  struct Entry {
    std::filesystem::path destination, temporary;
    std::unique_ptr<InterruptCleanup> cleanup;
  };
  std::vector<Entry> entries_;
};

// What the signal handler does, callable directly (tests): removes every
// registered temporary. Async-signal-safe.
void RemoveRegisteredTemporaries();

}  // namespace rayspace::io

#include "io/atomic_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <system_error>

#include "base/error.h"

namespace rayspace::io {
namespace {

// --- Registry of in-flight temporaries ---------------------------------------
// Fixed storage, so that the signal handler reads it without allocating or
// locking. A slot is kFree, kBusy while a thread fills or empties it, or kReady.
constexpr int kSlots = 256;
constexpr int kFree = 0, kBusy = 1, kReady = 2;
struct Slot {
  std::atomic<int> state{kFree};
  InterruptCleanup::Kind kind = InterruptCleanup::Kind::kFile;
  char path[4096] = {};
};
Slot slots[kSlots];

// Removes `name` under `parent` and, if it is a folder, everything in it (up to
// 16 levels). Only async-signal-safe calls: openat, getdents64, lseek, unlinkat.
void RemoveTreeAt(int parent, const char* name, int depth) {
  if (unlinkat(parent, name, 0) == 0 || depth > 16) return;
  const int fd = openat(parent, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return;
  alignas(8) char buffer[2048];
  for (int pass = 0; pass < 64; ++pass) {  // entries removed while listing: list again
    lseek(fd, 0, SEEK_SET);
    bool removed = false;
    for (;;) {
      const long bytes = syscall(SYS_getdents64, fd, buffer, sizeof(buffer));
      if (bytes <= 0) break;
      for (long offset = 0; offset < bytes;) {
        const auto* entry = reinterpret_cast<const struct dirent64*>(buffer + offset);
        offset += entry->d_reclen;
        const char* n = entry->d_name;
        if (n[0] == '.' && (n[1] == '\0' || (n[1] == '.' && n[2] == '\0'))) continue;
        RemoveTreeAt(fd, n, depth + 1);
        removed = true;
      }
    }
    if (!removed) break;
  }
  close(fd);
  unlinkat(parent, name, AT_REMOVEDIR);
}

constexpr int kSignals[3] = {SIGINT, SIGTERM, SIGHUP};

extern "C" void OnInterrupt(int signal_number) {
  RemoveRegisteredTemporaries();
  // End as killed by the signal (exit status 128 + N), with the default action.
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  sigemptyset(&default_action.sa_mask);
  sigaction(signal_number, &default_action, nullptr);
  raise(signal_number);  // delivered when this handler returns
}

void InstallHandlersOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int i = 0; i < 3; ++i) {
      struct sigaction current {};
      if (sigaction(kSignals[i], nullptr, &current) != 0) continue;
      // Leave ignored signals (nohup) and a host program's own handlers alone.
      if (current.sa_handler != SIG_DFL || (current.sa_flags & SA_SIGINFO)) continue;
      struct sigaction action {};
      action.sa_handler = OnInterrupt;
      sigemptyset(&action.sa_mask);
      for (int s : kSignals) sigaddset(&action.sa_mask, s);
      sigaction(kSignals[i], &action, nullptr);
    }
  });
}

std::filesystem::path TemporaryPathFor(const std::filesystem::path& destination) {
  static std::atomic<int> counter{0};
  // Keep the extension last: writers such as OpenImageIO pick the format from it.
  std::filesystem::path temporary = destination;
  std::string name = ".";
  name.append(destination.stem().string());
  name.append(".tmp");
  name.append(std::to_string(::getpid()));
  name.append("_");
  name.append(std::to_string(counter++));
  name.append(destination.extension().string());
  temporary.replace_filename(name);
  return temporary;
}

}  // namespace

void RemoveRegisteredTemporaries() {
  for (Slot& slot : slots) {
    if (slot.state.load(std::memory_order_acquire) != kReady) continue;
    if (slot.kind == InterruptCleanup::Kind::kFile) {
      unlink(slot.path);
    } else {
      RemoveTreeAt(AT_FDCWD, slot.path, 0);
    }
  }
}

InterruptCleanup::InterruptCleanup(const std::filesystem::path& path, Kind kind) : slot_(-1) {
  InstallHandlersOnce();
  std::error_code error;
  std::filesystem::path absolute = std::filesystem::absolute(path, error);
  if (error) absolute = path;
  const std::string text = absolute.string();
  if (text.size() >= sizeof(Slot::path)) return;
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (!slots[i].state.compare_exchange_strong(expected, kBusy, std::memory_order_acquire)) {
      continue;
    }
    std::memcpy(slots[i].path, text.c_str(), text.size() + 1);
    slots[i].kind = kind;
    slots[i].state.store(kReady, std::memory_order_release);
    slot_ = i;
    return;
  }
}

InterruptCleanup::~InterruptCleanup() {
  if (slot_ >= 0) slots[slot_].state.store(kFree, std::memory_order_release);
}

void WriteFileAtomic(const std::filesystem::path& destination,
                     const std::function<void(const std::filesystem::path&)>& write) {
  std::error_code status;
  if (std::filesystem::is_directory(destination, status)) {
    throw InputError(destination.string() + ": is a directory, expected a file name");
  }
  if (destination.has_parent_path()) EnsureDirectory(destination.parent_path());
  const std::filesystem::path temporary = TemporaryPathFor(destination);
  const InterruptCleanup cleanup(temporary, InterruptCleanup::Kind::kFile);
  try {
    write(temporary);
    std::error_code error;
    std::filesystem::rename(temporary, destination, error);
    if (error) {
      throw InputError(destination.string() + ": cannot write file (" + error.message() + ")");
    }
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
}

void WriteTextFileAtomic(const std::filesystem::path& destination, std::string_view contents) {
  WriteFileAtomic(destination, [&](const std::filesystem::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.close();
    if (!out) throw InputError(destination.string() + ": cannot write file");
  });
}

void EnsureDirectory(const std::filesystem::path& directory) {
  std::error_code error;
  std::filesystem::create_directories(directory, error);
  if (error || !std::filesystem::is_directory(directory)) {
    throw InputError(directory.string() + ": cannot create directory (" + error.message() + ")");
  }
}

void CheckOutputDirectory(const std::filesystem::path& directory, ExistingOutput policy, bool force,
                          std::string_view force_option) {
  if (directory.empty()) throw InputError("-o: an output directory is required");
  const std::string where = "-o " + directory.string();
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(directory, error);
  if (!std::filesystem::exists(status)) return;
  if (!std::filesystem::is_directory(status)) {
    throw InputError(where + ": exists and is not a directory");
  }
  if (policy == ExistingOutput::kWritable) {
    if (::access(directory.c_str(), W_OK | X_OK) != 0) {
      throw InputError(where + ": directory is not writable");
    }
    return;
  }
  if (!force && !std::filesystem::is_empty(directory, error)) {
    throw InputError(where + ": directory is not empty (" +
                     (force_option.empty()
                          ? std::string("nothing is overwritten")
                          : "use " + std::string(force_option) + " to write into it") +
                     ")");
  }
}

}  // namespace rayspace::io

namespace rayspace::io {

OwnedDirectory::OwnedDirectory(const std::filesystem::path& directory) {
  std::error_code error;
  const std::filesystem::path absolute = std::filesystem::absolute(directory).lexically_normal();
  std::filesystem::path top;
  for (std::filesystem::path p = absolute; !p.empty() && !std::filesystem::exists(p, error);
       p = p.parent_path()) {
    top = p;
    if (p == p.parent_path()) break;
  }
  if (!top.empty()) {
    cleanup_ = std::make_unique<InterruptCleanup>(top, InterruptCleanup::Kind::kTree);
    created_ = top;
  }
  EnsureDirectory(absolute);
}

OwnedDirectory::~OwnedDirectory() {
  if (created_.empty()) return;
  std::error_code ignored;
  std::filesystem::remove_all(created_, ignored);
}

void OwnedDirectory::Commit() {
  created_.clear();
  cleanup_.reset();
}

std::filesystem::path OutputGroup::Staged(const std::filesystem::path& destination) {
  std::error_code status;
  if (std::filesystem::is_directory(destination, status)) {
    throw InputError(destination.string() + ": is a directory, expected a file name");
  }
  if (destination.has_parent_path()) EnsureDirectory(destination.parent_path());
  Entry entry;
  entry.destination = destination;
  entry.temporary = TemporaryPathFor(destination);
  entry.cleanup =
      std::make_unique<InterruptCleanup>(entry.temporary, InterruptCleanup::Kind::kFile);
  entries_.push_back(std::move(entry));
  return entries_.back().temporary;
}

void OutputGroup::Commit() {
  for (Entry& entry : entries_) {
    std::error_code error;
    std::filesystem::rename(entry.temporary, entry.destination, error);
    if (error) {
      throw InputError(entry.destination.string() + ": cannot write file (" + error.message() +
                       ")");
    }
    entry.temporary.clear();
    entry.cleanup.reset();
  }
  entries_.clear();
}

OutputGroup::~OutputGroup() {
  for (const Entry& entry : entries_) {
    std::error_code ignored;
    if (!entry.temporary.empty()) std::filesystem::remove(entry.temporary, ignored);
  }
}

}  // namespace rayspace::io

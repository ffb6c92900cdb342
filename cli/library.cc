// Loading librayspace.so (cli/library.h) and the -j/-q options it is configured with.
// Part of the `rayspace` executable: nothing here may need OpenCV, OpenImageIO, TBB ...
#include "cli/library.h"

#include <dlfcn.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include "base/error.h"
#include "cli/command.h"

namespace rayspace::cli {
namespace {

// The parsed subcommand's -j/-q, set when its options are complete (before --help is
// handled, so nothing is loaded here).
CommonOptions applied_options;
int thread_count = 0;  // in effect once the library is loaded

const LibraryCalls* Load() {
  std::error_code error;
  const std::filesystem::path executable = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) throw std::runtime_error("cannot find the rayspace executable: " + error.message());
  const std::filesystem::path file = executable.parent_path() / "librayspace.so";
  void* handle = dlopen(file.c_str(), RTLD_LAZY | RTLD_LOCAL);
  if (handle == nullptr) throw std::runtime_error(std::string("cannot load ") + dlerror());
  const auto* calls = static_cast<const LibraryCalls*>(dlsym(handle, kLibraryCallsSymbol));
  if (calls == nullptr) {
    throw std::runtime_error(file.string() + ": no " + kLibraryCallsSymbol + " (a stale build?)");
  }
  thread_count = calls->configure(applied_options.threads, applied_options.quiet);
  return calls;
}

}  // namespace

const LibraryCalls& Library() {
  static const LibraryCalls* const calls = Load();  // never unloaded
  return *calls;
}

CommonOptions& AddCommonOptions(CLI::App& subcommand) {
  auto* options = Keep(CommonOptions());
  subcommand.add_option("-j,--threads", options->threads, "Threads (0 = all cores)")
      ->capture_default_str();
  subcommand.add_flag("-q,--quiet", options->quiet, "No progress bars or logs");
  subcommand.parse_complete_callback([options] {
    if (options->threads < 0) throw InputError("--threads: expected 0 (all cores) or more");
    applied_options = *options;
  });
  return *options;
}

int ThreadCount() {
  Library();
  return thread_count;
}

}  // namespace rayspace::cli

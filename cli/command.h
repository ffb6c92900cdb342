// The `rayspace` subcommand table.
//
// Each cli/<name>_command.cc registers itself at static-initialisation time:
//
//   namespace { const bool registered = rayspace::cli::RegisterCommand(
//       {"glc", "General Linear Camera tools", &AddGlcCommand}); }
//
// AddGlcCommand(app) adds its CLI11 subcommand (with options bound to a library
// options struct) and sets the callback. A callback validates options, makes one
// library call through Library() (cli/library.h: the executable does not link the
// libraries, they are loaded when a command runs) and returns normally; bad input
// throws rayspace::InputError (exit code 2), anything else that throws is a runtime
// failure (exit code 1). No math and no file formats live in cli/.
#pragma once

#include <charconv>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

namespace rayspace::cli {

struct Command {
  std::string name;
  std::string help;
  void (*add)(CLI::App& subcommand);  // configure options and callback
};

bool RegisterCommand(Command command);

// Option values: CLI11 binds options to variables that must outlive the parse.
// Keep(value) moves `value` into storage owned by the command table (freed at
// exit, so leak checkers see no leak) and returns a pointer to it.
std::vector<std::shared_ptr<void>>& KeptOptionValues();
template <typename T>
T* Keep(T value) {
  auto owned = std::make_shared<T>(std::move(value));
  T* pointer = owned.get();
  KeptOptionValues().push_back(std::move(owned));
  return pointer;
}

// For options read into uint64_t (seeds): CLI11 2.1 would wrap "-1" to 2^64 - 1,
// and 2^64 + 1 to 1, without a word.
inline const CLI::Validator kUint64(
    [](std::string& value) {
      uint64_t parsed = 0;
      const char* end = value.data() + value.size();
      const auto [stop, error] = std::from_chars(value.data(), end, parsed);
      return !value.empty() && error == std::errc() && stop == end
                 ? std::string()
                 : "must be a whole number in 0.." +
                       std::to_string(std::numeric_limits<uint64_t>::max()) + ", got " + value;
    },
    "UINT");

// -j/--threads N (0 = all cores) and -q/--quiet on a subcommand. The values take
// effect (TBB, OpenCV, OpenImageIO, Ceres thread counts; progress bars) when the
// callback's first Library() call loads the library.
struct CommonOptions {
  int threads = 0;
  bool quiet = false;
};
CommonOptions& AddCommonOptions(CLI::App& subcommand);

// Thread count to use for a library call (Ceres takes it explicitly); loads the
// library.
int ThreadCount();

}  // namespace rayspace::cli

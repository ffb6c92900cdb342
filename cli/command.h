// The `rayspace` subcommand table.
//
// Each cli/<name>_command.cc registers itself at static-initialisation time:
//
//   namespace { const bool registered = rayspace::cli::RegisterCommand(
//       {"glc", "General Linear Camera tools", &AddGlcCommand}); }
//
// AddGlcCommand(app) adds its CLI11 subcommand (with options bound to a library
// options struct) and sets the callback. A callback validates options, makes one
// library call and returns normally; bad input throws rayspace::InputError (exit
// code 2), anything else that throws is a runtime failure (exit code 1).
// No math and no file formats live in cli/.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace rayspace::cli {

struct Command {
  std::string name;
  std::string help;
  void (*add)(CLI::App& subcommand);  // configure options and callback
};

bool RegisterCommand(Command command);

// -j/--threads N (0 = all cores) and -q/--quiet on a subcommand. The values take
// effect (TBB, OpenCV, OpenImageIO, Ceres thread counts; progress bars) before the
// subcommand's callback runs.
struct CommonOptions {
  int threads = 0;
  bool quiet = false;
};
CommonOptions& AddCommonOptions(CLI::App& subcommand);

// Thread count to use for a library call (Ceres takes it explicitly).
int ThreadCount();

}  // namespace rayspace::cli

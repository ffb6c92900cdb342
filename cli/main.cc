// rayspace: multiperspective rendering with General Linear Cameras.
// Exit codes: 0 success, 1 runtime failure, 2 usage or input error.
#include <opencv2/core.hpp>
#include <OpenImageIO/imageio.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <vector>

#include "base/error.h"
#include "cli/command.h"
#include "io/progress.h"

namespace rayspace::cli {
namespace {

std::vector<Command>& Commands() {
  static std::vector<Command> commands;
  return commands;
}

std::unique_ptr<tbb::global_control> thread_limit;
int thread_count = 0;

void ApplyCommonOptions(const CommonOptions& options) {
  if (options.threads < 0) throw InputError("--threads: expected 0 (all cores) or more");
  thread_count = options.threads == 0 ? tbb::info::default_concurrency() : options.threads;
  thread_limit = std::make_unique<tbb::global_control>(
      tbb::global_control::max_allowed_parallelism, static_cast<size_t>(thread_count));
  cv::setNumThreads(thread_count);
  OIIO::attribute("threads", thread_count);
  io::Progress::SetGloballyQuiet(options.quiet);
}

}  // namespace

std::vector<std::shared_ptr<void>>& KeptOptionValues() {
  static std::vector<std::shared_ptr<void>> values;
  return values;
}

bool RegisterCommand(Command command) {
  Commands().push_back(std::move(command));
  return true;
}

CommonOptions& AddCommonOptions(CLI::App& subcommand) {
  auto* options = Keep(CommonOptions());
  subcommand.add_option("-j,--threads", options->threads, "Threads (0 = all cores)")
      ->capture_default_str();
  subcommand.add_flag("-q,--quiet", options->quiet, "No progress bars or logs");
  subcommand.parse_complete_callback([options] { ApplyCommonOptions(*options); });
  return *options;
}

int ThreadCount() { return thread_count > 0 ? thread_count : tbb::info::default_concurrency(); }

}  // namespace rayspace::cli

int main(int argc, char** argv) {
  using rayspace::cli::Commands;
  CLI::App app{"rayspace: multiperspective rendering with General Linear Cameras\n"
               "Exit codes: 0 success, 1 runtime failure, 2 usage or input error."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "rayspace 0.1.0");
  std::sort(Commands().begin(), Commands().end(),
            [](const auto& a, const auto& b) { return a.name < b.name; });
  for (const auto& command : Commands()) {
    CLI::App* subcommand = app.add_subcommand(command.name, command.help);
    command.add(*subcommand);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    if (error.get_exit_code() == 0) return app.exit(error);  // --help, --version
    // One line, like every other error (CLI11's own format takes two).
    std::cerr << "rayspace: error: " << rayspace::FirstLine(error.what()) << " (see --help)\n";
    return 2;
  } catch (const rayspace::InputError& error) {
    std::cerr << "rayspace: error: " << rayspace::FirstLine(error.what()) << "\n";
    return 2;
  } catch (const std::exception& error) {
    std::cerr << "rayspace: failure: " << rayspace::FirstLine(error.what()) << "\n";
    return 1;
  }
  return 0;
}

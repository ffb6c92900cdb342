// rayspace: multiperspective rendering with General Linear Cameras.
// Exit codes: 0 success, 1 runtime failure, 2 usage or input error.
#include <cstdio>
#include <exception>
#include <iostream>
#include <vector>

#include "base/error.h"
#include "cli/command.h"

namespace rayspace::cli {
namespace {

std::vector<Command>& Commands() {
  static std::vector<Command> commands;
  return commands;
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

}  // namespace rayspace::cli

int main(int argc, char** argv) {
  using rayspace::cli::Commands;
  CLI::App app{
      "rayspace: multiperspective rendering with General Linear Cameras\n"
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

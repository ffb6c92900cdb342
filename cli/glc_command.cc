// `rayspace glc`: General Linear Camera tools.
//   rayspace glc classify [FILE|-] [-o OUT] [--details]
#include <filesystem>
#include <optional>
#include <string>

#include "cli/command.h"
#include "glc/io/classify_json.h"

namespace rayspace::cli {
namespace {

struct ClassifyState {
  std::string input = "-";
  std::string output;
  glc::io::ClassifyJsonOptions options;
};

void AddGlcCommand(CLI::App& app) {
  app.require_subcommand(1);
  auto* state = Keep(ClassifyState());
  CLI::App* classify = app.add_subcommand(
      "classify",
      "Classify GLCs given by three generator rays (paper Table 1): type, centre, slits "
      "or direction, as JSON");
  classify->add_option("input", state->input,
                       "JSON file: one case {\"rays\": [...], \"normal\": [...]} or an array "
                       "of cases; '-' reads stdin")
      ->capture_default_str();
  classify->add_option("-o,--output", state->output, "Write the JSON here (default: stdout)");
  classify->add_flag("--details", state->options.details,
                     "Also report roots, normalised coefficients and decision margins");
  AddCommonOptions(*classify);
  classify->callback([state] {
    std::optional<std::filesystem::path> output;
    if (!state->output.empty()) output = state->output;
    glc::io::ClassifyFile(state->input, output, state->options);
  });
}

const bool registered =
    RegisterCommand({"glc", "General Linear Camera tools (classify)", &AddGlcCommand});

}  // namespace
}  // namespace rayspace::cli

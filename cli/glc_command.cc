// `rayspace glc`: General Linear Camera tools.
//   rayspace glc classify [FILE|-] [-o OUT] [--details]
//   rayspace glc project [FILE|-] [-o OUT]
#include <filesystem>
#include <optional>
#include <string>

#include "cli/command.h"
#include "cli/library.h"
#include "glc/io/classify_json.h"
#include "glc/io/project_json.h"

namespace rayspace::cli {
namespace {

struct ClassifyState {
  std::string input = "-";
  std::string output;
  glc::io::ClassifyJsonOptions options;
};

struct ProjectState {
  std::string input = "-";
  std::string output;
};

std::optional<std::filesystem::path> OutputPath(const std::string& output) {
  if (output.empty()) return std::nullopt;
  return output;
}

void AddGlcCommand(CLI::App& app) {
  app.require_subcommand(1);
  auto* state = Keep(ClassifyState());
  CLI::App* classify = app.add_subcommand(
      "classify",
      "Classify GLCs given by three generator rays (paper Table 1): type, centre, slits "
      "or direction, as JSON");
  classify
      ->add_option("input", state->input,
                   "JSON file: one case {\"rays\": [...], \"normal\": [...]} or an array "
                   "of cases; '-' reads stdin")
      ->capture_default_str();
  classify->add_option("-o,--output", state->output, "Write the JSON here (default: stdout)");
  classify->add_flag("--details", state->options.details,
                     "Also report roots, normalised coefficients and decision margins");
  AddCommonOptions(*classify);
  classify->callback([state] {
    Library().classify_file(state->input, OutputPath(state->output), state->options);
  });

  auto* project_state = Keep(ProjectState());
  CLI::App* project = app.add_subcommand(
      "project",
      "Project 3D points into GLCs (the unique ray through each point): image coordinates "
      "(a, b) and the ray, or the singular set (centre, slit, EPI plane) the point lies on, "
      "as JSON");
  project
      ->add_option("input", project_state->input,
                   "JSON file: one case {\"rays\": [...], \"normal\": [...], \"points\": "
                   "[[x,y,z], ...]} or an array of cases; '-' reads stdin")
      ->capture_default_str();
  project->add_option("-o,--output", project_state->output,
                      "Write the JSON here (default: stdout)");
  AddCommonOptions(*project);
  project->callback([project_state] {
    Library().project_file(project_state->input, OutputPath(project_state->output));
  });
}

const bool registered =
    RegisterCommand({"glc", "General Linear Camera tools (classify, project)", &AddGlcCommand});

}  // namespace
}  // namespace rayspace::cli

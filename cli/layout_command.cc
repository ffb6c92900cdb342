// `rayspace layout KIND SEQUENCE -o LAYOUT.json`: generate a layout from a
// sequence (apps/layout_generators.h); prints what it chose.
#include <algorithm>
#include <exception>
#include <filesystem>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include "apps/layout_generators.h"
#include "base/error.h"
#include "cli/command.h"
#include "cli/library.h"
#include "mosaic/io/layout_json.h"

namespace rayspace::cli {
namespace {

namespace fs = std::filesystem;

void Write(const apps::GeneratedLayout& generated, const fs::path& output, bool quiet) {
  Library().save_layout(generated.layout, output);
  if (!quiet) std::cerr << generated.summary.dump(2) << "\n";
}

// A `layout KIND` subcommand with the two arguments every kind has: the sequence
// and -o. The kind then adds its own options and calls Finish.
CLI::App* AddKind(CLI::App& layout, const std::string& name, const std::string& description,
                  const std::string& sequence_help, fs::path* sequence, fs::path* output) {
  CLI::App* app = layout.add_subcommand(name, description);
  app->add_option("sequence", *sequence, sequence_help)->required();
  app->add_option("-o,--output", *output, "Layout JSON to write")->required();
  return app;
}

// The options every kind ends with (--cell, --views-per-ray, -j, -q), and the
// callback: `make` builds the layout, which is written to `output`.
// --cell auto writes "cell_px": "auto" (mosaic/adaptive_cells.h) with min_px the
// smaller of 4 and the kind's default cell, which the kind's own geometry keeps using.
void Finish(CLI::App& app, int* cell_px, int* views_per_ray, const fs::path* output,
            std::function<apps::GeneratedLayout()> make) {
  std::string* cell = Keep(std::to_string(*cell_px));
  app.add_option("--cell", *cell, "Mesh cell [px], or auto: cells adapted to where the rays curve")
      ->capture_default_str();
  app.add_option("--views-per-ray", *views_per_ray, "Light field views blended per ray")
      ->capture_default_str();
  const CommonOptions* common = &AddCommonOptions(app);
  app.callback([common, output, cell, cell_px, make = std::move(make)] {
    const bool adaptive = *cell == "auto";
    if (!adaptive) {
      size_t used = 0;
      try {
        *cell_px = std::stoi(*cell, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != cell->size()) {
        throw InputError("--cell: expected a cell size in pixels or auto, got \"" + *cell + "\"");
      }
    }
    apps::GeneratedLayout generated = make();
    if (adaptive) {
      mosaic::AdaptiveCellSpec& spec = generated.layout.adaptive_cells.emplace();
      spec.min_px = std::min(spec.min_px, *cell_px);
    }
    Write(generated, *output, common->quiet);
  });
}

void AddPanorama(CLI::App& layout) {
  struct State {
    fs::path sequence, output;
    apps::PanoramaOptions options;
    std::string transition = "blend";
  };
  auto* state = Keep(State());
  CLI::App* app = AddKind(
      layout, "panorama",
      "Figure 10 panorama of a flight: key views along the path, blended or strip transitions",
      "Sequence file (views.json)", &state->sequence, &state->output);
  app->add_option("--every-m", state->options.every_m,
                  "A key view every M metres along the ground track (0 = automatic)");
  app->add_option("--every", state->options.every_views,
                  "A key view every K views (0 = automatic)");
  app->add_option("--transition", state->transition, "blend | pushbroom | xslit")
      ->capture_default_str();
  app->add_option("--transition-width", state->options.transition_fraction,
                  "Transition width as a fraction of the key spacing, (0, 1)")
      ->capture_default_str();
  app->add_option("--height", state->options.height,
                  "Output height [px] (0 = from the resolution)");
  app->add_option("--ground-resolution", state->options.ground_resolution,
                  "Metres per output pixel on the dominant plane (0 = the first key view's)");
  Finish(*app, &state->options.cell_px, &state->options.views_per_ray, &state->output, [state] {
    state->options.transition = Library().parse_transition(state->transition, "--transition");
    return Library().make_panorama_layout(state->sequence, state->options);
  });
}

void AddStrip(CLI::App& layout) {
  struct State {
    fs::path sequence, output;
    apps::StripOptions options;
    std::string kind = "pushbroom";
  };
  auto* state = Keep(State());
  CLI::App* app =
      AddKind(layout, "strip",
              "One pushbroom or cross-slit strip over a straight flight, first to last view",
              "Sequence file (views.json)", &state->sequence, &state->output);
  app->add_option("--kind", state->kind, "pushbroom | xslit")->capture_default_str();
  app->add_option("--height", state->options.height,
                  "Output height [px] (0 = from the resolution)");
  app->add_option("--ground-resolution", state->options.ground_resolution,
                  "Metres per output pixel on the dominant plane (0 = the first view's)");
  Finish(*app, &state->options.cell_px, &state->options.views_per_ray, &state->output, [state] {
    state->options.kind = Library().parse_transition(state->kind, "--kind");
    return Library().make_strip_layout(state->sequence, state->options);
  });
}

void AddOmni(CLI::App& layout) {
  struct State {
    fs::path sequence, output;
    apps::OmniOptions options;
  };
  auto* state = Keep(State());
  CLI::App* app = AddKind(layout, "omni",
                          "Omni-perspective 360 degree image of a turntable object (Figure 11c)",
                          "Turntable sequence file (views.json)", &state->sequence, &state->output);
  app->add_option("--radius", state->options.radius,
                  "Metres from the turntable axis where neighbouring strips join (0 = from the "
                  "depth maps)");
  app->add_option("--start", state->options.start_view,
                  "Id of the leftmost view (default: the sequence's first)");
  app->add_option("--transition-width", state->options.transition_fraction,
                  "Blend between neighbouring strips as a fraction of their pitch, [0, 1)")
      ->capture_default_str();
  Finish(*app, &state->options.cell_px, &state->options.views_per_ray, &state->output,
         [state] { return Library().make_omni_layout(state->sequence, state->options); });
}

void AddNeocubist(CLI::App& layout) {
  struct State {
    fs::path sequence, output;
    apps::NeocubistOptions options;
    std::vector<std::string> regions;
  };
  auto* state = Keep(State());
  CLI::App* app =
      AddKind(layout, "neocubist",
              "Collage of named regions of turntable views over a base view (Figures 1, 11b)",
              "Turntable sequence file (views.json)", &state->sequence, &state->output);
  app->add_option("--base", state->options.base_view,
                  "Id of the base view (default: the sequence's first)");
  app->add_option("--region", state->regions,
                  "[NAME=]VIEW:X0,Y0,X1,Y1: a rectangle of that view's pixels, placed where the "
                  "base view sees its centre (repeatable)")
      ->required();
  app->add_flag(
      "--transparent", [state](int64_t) { state->options.background_from_base = false; },
      "Leave pixels no view sees transparent (default: the base view's background "
      "colour, its top-left pixel)");
  app->add_option("--blend", state->options.blend_px, "Width of the blend around each region [px]")
      ->capture_default_str();
  Finish(*app, &state->options.cell_px, &state->options.views_per_ray, &state->output, [state] {
    for (const std::string& text : state->regions) {
      state->options.regions.push_back(Library().parse_neocubist_region(text, "--region"));
    }
    return Library().make_neocubist_layout(state->sequence, state->options);
  });
}

void Add(CLI::App& app) {
  app.require_subcommand(1);
  AddPanorama(app);
  AddStrip(app);
  AddOmni(app);
  AddNeocubist(app);
}

const bool registered = RegisterCommand(
    {"layout",
     "Generate a layout from a sequence: panorama (Figure 10), strip, omni (Figure 11c), "
     "neocubist (Figures 1, 11b)",
     &Add});

}  // namespace
}  // namespace rayspace::cli

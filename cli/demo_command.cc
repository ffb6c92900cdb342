// `rayspace demo [-o DIR]`: the embedded default — a multiperspective panorama of
// a virtual flight over the built-in city, rendered from the light field and
// compared with its ray-traced ground truth (apps/demo.h).
#include <iostream>

#include "apps/demo.h"
#include "cli/command.h"
#include "cli/library.h"

namespace rayspace::cli {
namespace {

void Add(CLI::App& app) {
  auto* options = Keep(apps::DemoOptions());
  auto* output = Keep(std::string(options->output.string()));
  app.add_option("-o,--output", *output, "Output directory")->capture_default_str();
  app.add_option("--seed", options->seed, "City seed")->check(kUint64)->capture_default_str();
  app.add_option("--width", options->image_width, "Source view width (pixels)")
      ->capture_default_str();
  app.add_option("--height", options->image_height, "Source view height (pixels)")
      ->capture_default_str();
  app.add_option("--spacing", options->frame_spacing, "Metres between source views")
      ->capture_default_str();
  app.add_flag("!--no-snap", options->snap_spacing_to_pixels,
               "Do not round the spacing to whole ground pixels");
  app.add_option("--key-views", options->key_views, "Pinhole key views in the panorama")
      ->capture_default_str();
  app.add_option("--cell", options->cell_px, "Mesh cell size (pixels)")->capture_default_str();
  app.add_option("--views-per-ray", options->views_per_ray, "Light-field views blended per ray")
      ->capture_default_str();
  auto* depth = Keep(std::string("ray-traced"));
  app.add_option("--depth", *depth,
                 "Depth maps of the light field: ray-traced with the views, or estimated from "
                 "the images as `rayspace depth` does (the ray-traced ones withheld)")
      ->check(CLI::IsMember({"ray-traced", "estimated"}))
      ->capture_default_str();
  const CommonOptions* common = &AddCommonOptions(app);
  app.callback([options, output, depth, common] {
    options->output = *output;
    options->quiet = common->quiet;
    options->depth =
        *depth == "estimated" ? apps::DemoDepth::kEstimated : apps::DemoDepth::kRayTraced;
    const apps::DemoResult result = Library().run_demo(*options);
    if (!common->quiet) {
      const nlohmann::json& r = result.report;
      std::cerr << "rayspace demo: wrote " << *output << " (" << r["timings_s"]["total_s"]
                << " s): transition bands ";
      if (options->depth == apps::DemoDepth::kEstimated) {
        std::cerr << r["psnr_db"] << " dB with estimated depth maps, "
                  << r["psnr_db_ray_traced_depth"] << " dB with the ray-traced ones, ";
      } else {
        std::cerr << r["psnr_db"] << " dB with ray-traced depth maps, ";
      }
      std::cerr << r["psnr_db_plane_proxy"] << " dB with a plane; all pixels "
                << r["psnr_db_all_pixels"] << " dB, copied regions " << r["psnr_db_copied_regions"]
                << " dB\n";
    }
  });
}

const bool registered = RegisterCommand(
    {"demo", "Multiperspective panorama of a virtual flight over the built-in city", &Add});

}  // namespace
}  // namespace rayspace::cli

// `rayspace render LAYOUT -o OUT`: render a multiperspective image from a layout
// (apps/render_job.h).
#include <iostream>
#include <optional>
#include <string>

#include "apps/render_job.h"
#include "cli/command.h"
#include "cli/library.h"
#include "scene/interpolation.h"

namespace rayspace::cli {
namespace {

void Add(CLI::App& app) {
  auto* job = Keep(apps::RenderJob());
  auto* layout_map = Keep(std::string());
  auto* ground_truth = Keep(std::string());
  auto* export_rays = Keep(std::string());
  auto* samples = Keep(int(1));
  app.add_option("layout", job->layout, "Layout JSON (see docs: layout format)")->required();
  app.add_option("-o,--output", job->output, "Output image (PNG 8/16-bit, TIFF 16-bit, EXR)")
      ->required();
  app.add_option("--layout-map", *layout_map, "Also write the triangle-type map (PNG)");
  auto* layout_overlay = Keep(std::string());
  app.add_option("--layout-overlay", *layout_overlay,
                 "Also write the mesh, coloured as the layout map, over the faded render (PNG)");
  app.add_option("--ground-truth", *ground_truth,
                 "Also ray trace the same rays in the sequence's synthetic scene");
  auto* layout_map_by = Keep(std::string("type"));
  app.add_option("--layout-map-by", *layout_map_by,
                 "Colour the layout map by GLC type, or by classification margin (red: on a "
                 "type boundary, green: clear)")
      ->check(CLI::IsMember({"type", "margin"}))
      ->capture_default_str();
  app.add_option("--export-rays", *export_rays,
                 "Also write per-pixel rays (origin xyz, direction xyz): float EXR with named "
                 "channels, or NumPy .npy (H x W x 6 float32)");
  CLI::Option* samples_option =
      app.add_option("--samples", *samples, "Supersampling per axis, 1-16 (default: the layout's)");
  auto* interpolation = Keep(std::string());
  app.add_option("--interpolation", *interpolation,
                 "Source-image kernel: bilinear, bicubic or lanczos3 (default: the layout's "
                 "radiance.interpolation, else bilinear)")
      ->check(CLI::IsMember({"bilinear", "bicubic", "lanczos3"}));
  auto* minification = Keep(std::string());
  app.add_option("--minification", *minification,
                 "Where an output pixel spans several source pixels: mip (the source images' "
                 "mip levels) or none (default: the layout's radiance.minification, else mip)")
      ->check(CLI::IsMember({"mip", "none"}));
  auto* pixel_type = Keep(std::string());
  app.add_option("--pixel-type", *pixel_type,
                 "Output pixel type: uint8, uint16, half, float (default: PNG uint8, TIFF "
                 "uint16, EXR half)")
      ->check(CLI::IsMember({"uint8", "uint16", "half", "float"}));
  app.add_option("--strip-rows", job->strip_rows, "Rows rendered and written at once")
      ->capture_default_str();
  auto* report = Keep(std::string());
  app.add_option("--report", *report,
                 "Also write the summary (with --ground-truth: the accuracy) to this JSON file");
  auto* quality = Keep(std::string());
  app.add_option("--quality", *quality,
                 "fast, best or auto: settings chosen from a trade table (--trade)")
      ->check(CLI::IsMember({"fast", "best", "auto"}));
  auto* trade = Keep(std::string());
  app.add_option("--trade", *trade, "trade.json written by `rayspace trade` for this layout");
  auto* target_db = Keep(double(0));
  CLI::Option* target_option = app.add_option(
      "--target-db", *target_db, "--quality auto: the fastest measured setting reaching this PSNR");
  auto* part = Keep(std::string());
  app.add_option("--part", *part,
                 "Render only part K of N (horizontal bands) into an EXR part file for "
                 "rayspace merge");
  app.add_flag("--fail-on-violations", job->fail_on_violations,
               "Exit with an error if the tiling breaks Table 2");
  app.add_flag("--sampling-planes", job->sampling_planes,
               "Fit sampling planes to the scene depth (paper sec. 5) and render with them");
  const CommonOptions* common = &AddCommonOptions(app);
  app.callback([job, layout_map, ground_truth, export_rays, samples, samples_option, common,
                pixel_type, report, quality, trade, target_db, target_option, part, layout_map_by,
                layout_overlay, interpolation, minification] {
    job->pixel_type = Library().pixel_type_from_name(*pixel_type);
    if (!report->empty()) job->report = *report;
    if (*quality == "fast") job->quality = apps::Quality::kFast;
    if (*quality == "best") job->quality = apps::Quality::kBest;
    if (*quality == "auto") job->quality = apps::Quality::kAuto;
    if (!trade->empty()) job->trade_table = *trade;
    if (target_option->count() > 0) job->target_db = *target_db;
    if (!layout_map->empty()) job->layout_map = *layout_map;
    if (!layout_overlay->empty()) job->layout_overlay = *layout_overlay;
    if (*layout_map_by == "margin") job->layout_map_colours = mosaic::LayoutMapColours::kMargin;
    if (!ground_truth->empty()) job->ground_truth = *ground_truth;
    if (!export_rays->empty()) job->export_rays = *export_rays;
    if (samples_option->count() > 0) job->supersampling = *samples;
    if (!interpolation->empty()) job->interpolation = scene::ParseInterpolation(*interpolation);
    if (!minification->empty()) job->minification = scene::ParseMinification(*minification);
    if (!part->empty()) job->part = Library().parse_part(*part, "--part");
    job->quiet = common->quiet;
    const apps::RenderJobResult result = Library().run_render_job(*job);
    if (!common->quiet) std::cerr << result.summary.dump(2) << "\n";
    for (const auto& warning : result.summary.value("warnings", nlohmann::json::array())) {
      std::cerr << "rayspace: warning: " << warning.get<std::string>() << "\n";
    }
  });
}

const bool registered = RegisterCommand(
    {"render", "Render a multiperspective image from a layout of GLC fragments", &Add});

}  // namespace
}  // namespace rayspace::cli

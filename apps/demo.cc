#include "apps/demo.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "apps/accuracy.h"
#include "base/error.h"
#include "base/stopwatch.h"
#include "calib/camera.h"
#include "calib/path.h"
#include "calib/sequence.h"
#include "depth/accuracy.h"
#include "depth/depth_job.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "lightfield/light_field.h"
#include "mosaic/io/layout_json.h"
#include "mosaic/io/layout_map.h"
#include "mosaic/io/tiling_report_json.h"
#include "mosaic/layout.h"
#include "mosaic/ray_mesh.h"
#include "mosaic/tiling_check.h"
#include "render/tiler.h"
#include "scene/scene.h"
#include "scene/synth.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;
void CheckOptions(const DemoOptions& o) {
  auto require = [](bool ok, const std::string& message) {
    if (!ok) throw InputError("demo: " + message);
  };
  require(o.image_width >= 16 && o.image_height >= 16, "image size: expected at least 16x16");
  require(
      std::isfinite(o.horizontal_fov_deg) && o.horizontal_fov_deg > 1 && o.horizontal_fov_deg < 150,
      "horizontal_fov_deg: expected 1..150");
  require(std::isfinite(o.altitude) && o.altitude > 0, "altitude: expected > 0");
  require(std::isfinite(o.flight_from_x) && std::isfinite(o.flight_to_x) &&
              o.flight_to_x > o.flight_from_x,
          "flight: expected from_x < to_x");
  require(std::isfinite(o.frame_spacing) && o.frame_spacing > 0, "frame_spacing: expected > 0");
  require(o.key_views >= 2, "key_views: expected 2 or more");
  require(o.crop_fraction > 0 && o.crop_fraction <= 1, "crop_fraction: expected in (0, 1]");
  require(o.cell_px >= 1, "cell_px: expected 1 or more");
  require(o.views_per_ray >= 1, "views_per_ray: expected 1 or more");
  require(o.source_supersampling >= 1 && o.source_supersampling <= 16,
          "source_supersampling: expected 1..16");
  require(o.truth_supersampling >= 1 && o.truth_supersampling <= 16,
          "truth_supersampling: expected 1..16");
  const int frames =
      static_cast<int>(std::lround((o.flight_to_x - o.flight_from_x) / o.frame_spacing)) + 1;
  require(frames >= o.key_views, "frame_spacing: the flight has " + std::to_string(frames) +
                                     " views, fewer than key_views");
  require(frames <= 5000, "frame_spacing: more than 5000 views");
}

}  // namespace

DemoResult RunDemo(const DemoOptions& options) {
  CheckOptions(options);
  const fs::path dir = fs::absolute(options.output).lexically_normal();
  io::CheckOutputDirectory(dir, io::ExistingOutput::kWritable);
  nlohmann::json timings = nlohmann::json::object();
  const auto total_start = Clock::now();

  // --- 0. DIR (with any missing parents: removed again if the run fails) and
  // the staging folder for the sequence (sibling of DIR). --------------------
  io::OwnedDirectory output_folder(dir);
  const fs::path staging =
      dir.parent_path() / (dir.filename().string() + ".partial-" + std::to_string(::getpid()));
  {
    std::error_code ignored;
    fs::remove_all(staging, ignored);
  }
  // Created here, removed with everything in it when the run ends (its sequence
  // has been moved into DIR by then) or is interrupted.
  const io::OwnedDirectory staging_folder(staging);

  // --- 1. Synthesise the flight. ------------------------------------------
  auto start = Clock::now();
  const std::unique_ptr<scene::Scene> city = scene::MakeBuiltinScene("city", options.seed);
  timings["scene_build_s"] = SecondsSince(start);
  start = Clock::now();
  calib::FlightPathOptions path;
  path.shape = calib::FlightShape::kLine;
  // Snap the spacing so that the ground moves by a whole number of pixels from
  // view to view: then the key views' integer placements align the ground
  // exactly and ground rays of the transitions land on source pixel centres.
  const double focal_px = calib::FocalFromHorizontalFov(
      options.image_width, options.horizontal_fov_deg * 3.14159265358979323846 / 180.0);
  const double ground_px =
      options.snap_spacing_to_pixels
          ? std::max(1.0, std::round(options.frame_spacing * focal_px / options.altitude))
          : options.frame_spacing * focal_px / options.altitude;
  const double spacing = ground_px * options.altitude / focal_px;
  const int frame_count =
      static_cast<int>(std::lround((options.flight_to_x - options.flight_from_x) / spacing)) + 1;
  path.from = Eigen::Vector2d(options.flight_from_x, 0);
  path.to = Eigen::Vector2d(options.flight_from_x + (frame_count - 1) * spacing, 0);
  path.altitude = options.altitude;
  path.frame_count = frame_count;
  path.pitch_deg = 90;           // nadir
  path.heading_offset_deg = 90;  // image right = direction of travel
  path.image.width = options.image_width;
  path.image.height = options.image_height;
  path.image.horizontal_fov_deg = options.horizontal_fov_deg;
  const std::vector<calib::Camera> cameras = calib::GenerateFlightPath(path);
  calib::Sequence sequence;
  sequence.kind = calib::SequenceKind::kFlightPath;
  sequence.metadata = {{"generator", "rayspace demo"},
                       {"scene", "city"},
                       {"seed", options.seed},
                       {"supersampling", options.source_supersampling}};
  scene::SynthOutputOptions synth_output;
  synth_output.directory = staging / "sequence";
  synth_output.supersampling = options.source_supersampling;
  synth_output.quiet = options.quiet;
  sequence = scene::WriteSyntheticSequence(*city, cameras, std::move(sequence), synth_output);
  timings["synth_s"] = SecondsSince(start);

  // --- 1b. Estimated depth: the ray-traced maps withheld (depth::EstimateDepth
  // never reads a view's depth), depth from the images as `rayspace depth` does.
  const bool estimated = options.depth == DemoDepth::kEstimated;
  std::optional<calib::Sequence> estimated_sequence;
  nlohmann::json depth_report;
  if (estimated) {
    start = Clock::now();
    depth::DepthJob job;
    job.sequence = staging / "sequence" / "views.json";
    job.output = staging / "estimated_depth";
    job.options = options.depth_options;
    job.options.quiet = options.quiet;
    depth::DepthJobResult result = depth::RunDepthJob(job);
    timings["depth_estimate_s"] = SecondsSince(start);
    depth::DepthAccuracyMeter meter;
    for (size_t i = 0; i < sequence.views.size(); ++i) {
      meter.Add(io::ReadImage(*result.sequence.views[i].depth, io::PixelType::kFloat),
                io::ReadImage(*sequence.views[i].depth, io::PixelType::kFloat));
    }
    const depth::DepthAccuracy a = meter.Summary();
    depth_report = {{"coverage", a.coverage},
                    {"median_relative_error", a.median_relative_error},
                    {"p90_relative_error", a.p90_relative_error},
                    {"compared_with", "the ray-traced depth maps (withheld from the estimate)"},
                    {"options",
                     {{"neighbours", job.options.neighbours},
                      {"window", job.options.window},
                      {"hypotheses", job.options.hypotheses},
                      {"scale", job.options.scale},
                      {"consistency", job.options.consistency},
                      {"smoothing", job.options.smoothing}}}};
    estimated_sequence = std::move(result.sequence);
  }
  // The sequence the panorama is rendered from (and layout.json names).
  const calib::Sequence& used = estimated ? *estimated_sequence : sequence;
  const fs::path used_subfolder = estimated ? "estimated_depth" : "sequence";

  // --- 2. Layout: key views, cropped, placed so that the ground lines up. ---
  start = Clock::now();
  const int frames = static_cast<int>(sequence.views.size());
  std::vector<int> keys;
  for (int j = 0; j < options.key_views; ++j) {
    keys.push_back(static_cast<int>(
        std::lround(static_cast<double>(j) * (frames - 1) / (options.key_views - 1))));
  }
  const calib::Camera& first = sequence.views[keys[0]].camera;
  const int w = options.image_width, h = options.image_height;
  const int crop_w = std::max(2, static_cast<int>(std::lround(options.crop_fraction * w)));
  const double crop_x0 = -0.5 + std::floor((w - crop_w) / 2.0);
  std::vector<double> offsets;  // output x of each key view's pixel x (integer)
  for (int key : keys) {
    const calib::Camera& camera = sequence.views[key].camera;
    const Eigen::Vector3d center = calib::CameraCenter(camera);
    const Eigen::Vector3d ground(center.x(), center.y(), 0);
    const auto in_first = calib::ProjectToPixel(first, ground);
    const auto in_key = calib::ProjectToPixel(camera, ground);
    RAYSPACE_CHECK(in_first && in_key, "nadir views see the ground");
    const Eigen::Vector2d shift = *in_first - *in_key;
    RAYSPACE_CHECK(std::abs(shift.y()) < 1.0, "flight along image x, shift " << shift.transpose());
    offsets.push_back(std::round(shift.x()));
  }
  const double min_offset = *std::min_element(offsets.begin(), offsets.end());
  const double max_offset = *std::max_element(offsets.begin(), offsets.end());
  mosaic::Layout layout;
  layout.where = "demo layout";
  layout.sequence = staging / used_subfolder / "views.json";
  layout.width = static_cast<int>(max_offset - min_offset) + crop_w;
  layout.height = h;
  layout.cell_px = options.cell_px;
  layout.radiance.proxy = mosaic::ProxyChoice::kDepthMaps;
  layout.radiance.plane = glc::PlaneAtZ(0);  // the city's ground
  layout.radiance.views = options.views_per_ray;
  layout.supersampling = 1;
  nlohmann::json key_json = nlohmann::json::array();
  for (size_t j = 0; j < keys.size(); ++j) {
    mosaic::FragmentSpec fragment;
    fragment.name = "key" + std::to_string(j);
    fragment.kind = mosaic::FragmentKind::kView;
    fragment.view = sequence.views[keys[j]].id;
    fragment.crop = {
        {crop_x0, -0.5}, {crop_x0 + crop_w, -0.5}, {crop_x0 + crop_w, h - 0.5}, {crop_x0, h - 0.5}};
    // Fragment pixel x -> output x = x + offset - min_offset - (crop_x0 + 0.5).
    fragment.output_from_fragment =
        mosaic::MakePlacement(Eigen::Vector2d(offsets[j] - min_offset - (crop_x0 + 0.5), 0));
    layout.fragments.push_back(fragment);
    key_json.push_back({{"view", fragment.view},
                        {"x_m", calib::CameraCenter(sequence.views[keys[j]].camera).x()},
                        {"output_x0", offsets[j] - min_offset}});
  }
  mosaic::ValidateLayout(layout);

  // --- 3. Mesh, tiling check, layout map. ---------------------------------
  const mosaic::RayMesh mesh = mosaic::BuildMesh(layout, used);
  timings["mesh_s"] = SecondsSince(start);
  start = Clock::now();
  const mosaic::TilingReport tiling = mosaic::CheckTiling(mesh);
  const cv::Mat layout_map = mosaic::DrawLayoutMap(mesh, tiling);
  timings["tiling_check_s"] = SecondsSince(start);

  // --- 4. Renders. ---------------------------------------------------------
  render::RenderOptions render_options;
  render_options.supersampling = 1;
  render_options.quiet = options.quiet;
  render_options.export_rays = true;
  render_options.export_coverage = true;  // accuracy: holes and edges told apart
  start = Clock::now();
  lightfield::LightFieldOptions depth_options;
  depth_options.proxy = lightfield::DepthProxy::kDepthMaps;
  depth_options.plane = glc::PlaneAtZ(0);
  depth_options.views = options.views_per_ray;
  // Estimated maps have unknown pixels: the plane answers there (as `rayspace
  // render` does for a sequence with confidence maps).
  depth_options.plane_fallback = estimated;
  const lightfield::LightField depth_field(used, depth_options);
  const render::RenderResult panorama =
      render::Render(mesh, depth_field, &depth_field, render_options);
  timings[estimated ? "render_estimated_depth_s" : "render_depth_maps_s"] = SecondsSince(start);
  const lightfield::LightFieldStats depth_stats = depth_field.Stats();
  render_options.export_rays = false;

  // With estimated depth, the same panorama from the ray-traced maps beside it.
  std::optional<render::RenderResult> ray_traced;
  if (estimated) {
    start = Clock::now();
    lightfield::LightFieldOptions exact_options = depth_options;
    exact_options.plane_fallback = false;
    const lightfield::LightField exact_field(sequence, exact_options);
    ray_traced = render::Render(mesh, exact_field, &exact_field, render_options);
    timings["render_depth_maps_s"] = SecondsSince(start);
  }

  start = Clock::now();
  lightfield::LightFieldOptions plane_options;
  plane_options.proxy = lightfield::DepthProxy::kPlane;
  plane_options.plane = glc::PlaneAtZ(0);
  plane_options.views = options.views_per_ray;
  const lightfield::LightField plane_field(sequence, plane_options);
  const render::RenderResult plane =
      render::Render(mesh, plane_field, &plane_field, render_options);
  timings["render_plane_s"] = SecondsSince(start);

  start = Clock::now();
  render::RenderOptions truth_options = render_options;
  truth_options.supersampling = options.truth_supersampling;
  const render::RenderResult truth = render::Render(mesh, *city, nullptr, truth_options);
  timings["ground_truth_s"] = SecondsSince(start);

  // --- 5. Accuracy. --------------------------------------------------------
  start = Clock::now();
  const PixelLabels labels = LabelPixels(mesh, tiling, render_options.use_copy_path);
  const AccuracyReport accuracy =
      MeasureAccuracy(panorama.rgba, panorama.coverage, truth.rgba, truth.coverage, labels);
  const AccuracyReport plane_accuracy =
      MeasureAccuracy(plane.rgba, plane.coverage, truth.rgba, truth.coverage, labels);
  std::optional<AccuracyReport> ray_traced_accuracy;
  if (ray_traced) {
    ray_traced_accuracy =
        MeasureAccuracy(ray_traced->rgba, ray_traced->coverage, truth.rgba, truth.coverage, labels);
  }
  double pinhole_max_abs = 0;  // copied pixels vs the source view's own pixels, 8-bit units
  std::vector<cv::Mat> key_images(keys.size());
  for (int y = 0; y < mesh.height; ++y) {
    for (int x = 0; x < mesh.width; ++x) {
      if (!labels.copy.at<uint8_t>(y, x) || panorama.coverage.at<cv::Vec2f>(y, x)[0] < 1.0f) {
        continue;
      }
      const int copy = mosaic::CopyFragment(mesh, mosaic::TriangleAt(mesh, x, y));
      // The copy is a warp by an integer translation: the very source pixel.
      cv::Mat& image = key_images[copy];
      if (image.empty()) {
        image = io::ReadImage(sequence.views[keys[copy]].image, io::PixelType::kUint8);
      }
      const Eigen::Vector2d source =
          mesh.fragments[copy].output_from_fragment.inverse() * Eigen::Vector2d(x, y);
      const int sx = static_cast<int>(std::lround(source.x()));
      const int sy = static_cast<int>(std::lround(source.y()));
      if (sx < 0 || sy < 0 || sx >= image.cols || sy >= image.rows) continue;
      const cv::Vec3b s = image.at<cv::Vec3b>(sy, sx);
      const cv::Vec4f p = panorama.rgba.at<cv::Vec4f>(y, x);
      for (int c = 0; c < 3; ++c) {
        pinhole_max_abs = std::max(pinhole_max_abs, std::abs(p[c] * 255.0 - s[c]));
      }
    }
  }
  timings["accuracy_s"] = SecondsSince(start);

  nlohmann::json report;
  // The headline is the transition bands: the blended (cross-slit) regions that
  // the light field resamples; copied pinhole regions are the source pixels.
  auto db = [](const RegionAccuracy& r) {
    return r.psnr_db ? nlohmann::json(*r.psnr_db) : nlohmann::json();
  };
  report["psnr_db"] = db(accuracy.ray_lookup);
  report["psnr_db_region"] = "transition bands (ray-looked-up pixels of the blended regions)";
  report["psnr_db_all_pixels"] = db(accuracy.all);
  report["psnr_db_copied_regions"] = db(accuracy.copied);
  report["psnr_db_plane_proxy"] = db(plane_accuracy.ray_lookup);
  report["psnr_db_plane_proxy_all_pixels"] = db(plane_accuracy.all);
  report["covered_pixels"] = accuracy.all.pixels;
  report["light_field_holes"] = accuracy.unseen_compared;
  if (estimated) {
    report["depth"] =
        "estimated from the images and cameras by rayspace depth (the ray-traced depth maps "
        "withheld); the plane z = 0 where the estimate has no depth";
    report["depth_source"] = "estimated";
    report["psnr_db_ray_traced_depth"] = db(ray_traced_accuracy->ray_lookup);
    report["psnr_db_ray_traced_depth_all_pixels"] = db(ray_traced_accuracy->all);
    report["depth_estimate"] = depth_report;
    report["accuracy"] = {{"estimated_depth", ToJson(accuracy)},
                          {"depth_maps", ToJson(*ray_traced_accuracy)},
                          {"plane_z0", ToJson(plane_accuracy)},
                          {"pinhole_vs_source_max_abs_8bit", pinhole_max_abs}};
  } else {
    report["depth"] = "depth maps ray traced in the synthetic scene (exact, not estimated)";
    report["depth_source"] = "ray_traced";
    report["accuracy"] = {{"depth_maps", ToJson(accuracy)},
                          {"plane_z0", ToJson(plane_accuracy)},
                          {"pinhole_vs_source_max_abs_8bit", pinhole_max_abs}};
  }
  nlohmann::json per_type = nlohmann::json::object();
  for (glc::GlcType type : glc::kAllGlcTypes) {
    per_type[std::string(glc::ToString(type))] = tiling.counts[static_cast<int>(type)];
  }
  report["triangles_per_type"] = per_type;
  report["table2_violations"] = tiling.violations.size();
  report["tiling"] = mosaic::TilingReportToJson(tiling);
  report["sizes"] = {{"panorama", {mesh.width, mesh.height}},
                     {"source_views", {options.image_width, options.image_height}},
                     {"views", frames},
                     {"key_views", key_json},
                     {"cell_px", options.cell_px},
                     {"triangles", mesh.triangles.size()}};
  report["light_field"] = {{"views_per_ray", options.views_per_ray},
                           {"proxy", estimated ? "estimated depth maps" : "depth_maps"},
                           {"plane_fallback_rays", depth_stats.plane_fallbacks},
                           {"infinity_rays", depth_stats.infinity_rays},
                           {"filled_depth_pixels", depth_stats.filled_depth_pixels},
                           {"peak_resident_bytes", depth_stats.peak_resident_bytes},
                           {"block_loads", depth_stats.loads}};
  report["render_stats"] = {{"copy_pixels", panorama.stats.copy_pixels},
                            {"ray_pixels", panorama.stats.ray_pixels},
                            {"uncovered_pixels", panorama.stats.uncovered_pixels},
                            {"unseen_pixels", panorama.stats.unseen_pixels}};
  report["options"] = {{"seed", options.seed},
                       {"altitude_m", options.altitude},
                       {"frame_spacing_m", spacing},
                       {"frame_spacing_ground_px", ground_px},
                       {"snap_spacing_to_pixels", options.snap_spacing_to_pixels},
                       {"source_supersampling", options.source_supersampling},
                       {"truth_supersampling", options.truth_supersampling},
                       {"crop_fraction", options.crop_fraction}};

  // --- 6. Write: move the sequence in, then the files (each atomic). --------
  start = Clock::now();
  io::EnsureDirectory(dir);
  std::vector<fs::path> subfolders = {"sequence"};
  if (estimated) subfolders.push_back("estimated_depth");
  for (const fs::path& subfolder : subfolders) {
    const fs::path target = dir / subfolder;
    std::error_code error;
    fs::remove_all(target, error);
    fs::rename(staging / subfolder, target, error);
    if (error) {
      throw InputError(target.string() + ": cannot move the sequence there: " + error.message());
    }
  }
  layout.sequence = dir / used_subfolder / "views.json";
  layout.where = (dir / "layout.json").string();
  mosaic::SaveLayout(layout, dir / "layout.json");
  io::WriteImage(dir / "panorama.png", panorama.rgba, io::PixelType::kUint8);
  io::WriteImage(dir / "panorama_plane.png", plane.rgba, io::PixelType::kUint8);
  if (ray_traced) {
    io::WriteImage(dir / "panorama_ray_traced_depth.png", ray_traced->rgba, io::PixelType::kUint8);
  }
  io::WriteImage(dir / "ground_truth.png", truth.rgba, io::PixelType::kUint8);
  io::WriteImage(dir / "layout_map.png", layout_map, io::PixelType::kUint8);
  io::WriteImage(dir / "rays.exr", panorama.rays, io::PixelType::kFloat, render::kRayChannelNames);
  timings["write_s"] = SecondsSince(start);
  timings["total_s"] = SecondsSince(total_start);
  report["timings_s"] = timings;
  io::WriteJsonFileAtomic(dir / "report.json", report);
  output_folder.Commit();
  return DemoResult{report};
}

}  // namespace rayspace::apps

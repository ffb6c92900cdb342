#include "apps/render_job.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "apps/radiance_options.h"
#include "base/error.h"
#include "base/stopwatch.h"
#include "calib/sequence.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "lightfield/light_field.h"
#include "mosaic/adaptive_cells.h"
#include "mosaic/io/layout_json.h"
#include "mosaic/io/layout_map.h"
#include "mosaic/io/tiling_report_json.h"
#include "mosaic/layout.h"
#include "mosaic/ray_mesh.h"
#include "mosaic/sampling_plane.h"
#include "scene/scene.h"
#include "scene/synth.h"

namespace rayspace::apps {
namespace {

// Median of the known vertex depths (frame coordinates), 0 if none is known.
double MedianDepth(const std::vector<std::optional<double>>& depths) {
  std::vector<double> known;
  for (const std::optional<double>& depth : depths) {
    if (depth) known.push_back(*depth);
  }
  if (known.empty()) return 0;
  std::nth_element(known.begin(), known.begin() + known.size() / 2, known.end());
  return known[known.size() / 2];
}

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

void CheckImagePath(const std::filesystem::path& path, const std::string& option) {
  if (path.empty()) throw InputError(option + ": empty path");
  const std::string extension = Lower(path.extension().string());
  if (extension == ".jpg" || extension == ".jpeg") {
    throw InputError(option + " " + path.string() +
                     ": JPEG has no alpha channel; use PNG, TIFF or EXR");
  }
  if (!std::unique_ptr<OIIO::ImageOutput>(OIIO::ImageOutput::create(path.string()))) {
    throw InputError(option + " " + path.string() + ": no image writer for the extension \"" +
                     extension + "\"");
  }
}

nlohmann::json StatsJson(const render::RenderStats& s) {
  return {{"pixels", s.pixels},
          {"copy_pixels", s.copy_pixels},
          {"ray_pixels", s.ray_pixels},
          {"uncovered_pixels", s.uncovered_pixels},
          {"unseen_pixels", s.unseen_pixels},
          {"rays_sampled", s.rays_sampled},
          {"view_samples", s.view_samples},
          {"copy_triangles", s.copy_triangles}};
}

// Associated-alpha float RGBA over white, as 8-bit RGB (what a viewer shows).
void OverWhiteRgb8(const cv::Mat& rgba, cv::Mat out) {
  for (int y = 0; y < rgba.rows; ++y) {
    const auto* in = rgba.ptr<cv::Vec4f>(y);
    auto* rgb = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < rgba.cols; ++x) {
      const float white = 1.0f - std::clamp(in[x][3], 0.0f, 1.0f);
      for (int c = 0; c < 3; ++c) rgb[x][c] = cv::saturate_cast<uchar>(255.0f * (in[x][c] + white));
    }
  }
}

// The summary's mesh.adaptive: what adapting the cells did.
nlohmann::json AdaptationJson(const mosaic::CellAdaptation& a) {
  std::ostringstream why;
  why << a.cells << " cells of " << a.min_cell_px << ".." << a.max_cell_px << " px instead of "
      << a.fine_cells << " of " << a.fine_cell_px
      << " px: cells grow where the rays deviate from their linear interpolation by at most "
      << a.tolerance_px << " px";
  return {{"cells", a.cells},
          {"columns", a.columns},
          {"rows", a.rows},
          {"cell_px_range", {a.min_cell_px, a.max_cell_px}},
          {"uniform_cells", a.fine_cells},
          {"uniform_cell_px", a.fine_cell_px},
          {"max_error_px", a.max_error_px},
          {"tolerance_px", a.tolerance_px},
          {"why", why.str()}};
}

}  // namespace

RenderJobResult RunRenderJob(const RenderJob& job) {
  // --- Outputs first: nothing is rendered for a name that cannot be written.
  CheckImagePath(job.output, "-o");
  if (job.layout_map && Lower(job.layout_map->extension().string()) != ".png") {
    throw InputError("--layout-map " + job.layout_map->string() + ": expected a .png file");
  }
  if (job.layout_overlay && Lower(job.layout_overlay->extension().string()) != ".png") {
    throw InputError("--layout-overlay " + job.layout_overlay->string() + ": expected a .png file");
  }
  if (job.ground_truth) CheckImagePath(*job.ground_truth, "--ground-truth");
  if (job.report && Lower(job.report->extension().string()) != ".json") {
    throw InputError("--report " + job.report->string() + ": expected a .json file");
  }
  if (job.quality && !job.trade_table) {
    throw InputError(
        "--quality: needs --trade FILE (a trade.json written by `rayspace trade` "
        "for this layout)");
  }
  // The image's pixel type and the rays' format, as RenderToFiles will check them.
  render::CheckRenderFiles(
      {.image = job.output, .image_type = job.pixel_type, .rays = job.export_rays});
  if ((job.pixel_type == io::PixelType::kHalf || job.pixel_type == io::PixelType::kFloat) &&
      job.ground_truth && Lower(job.ground_truth->extension().string()) == ".png") {
    throw InputError("--pixel-type: " + job.ground_truth->string() +
                     ": PNG files hold 8/16-bit integers, not float");
  }
  {
    std::vector<std::filesystem::path> outputs = {job.output};
    if (job.layout_map) outputs.push_back(*job.layout_map);
    if (job.layout_overlay) outputs.push_back(*job.layout_overlay);
    if (job.ground_truth) outputs.push_back(*job.ground_truth);
    if (job.export_rays) outputs.push_back(*job.export_rays);
    if (job.report) outputs.push_back(*job.report);
    for (size_t i = 0; i < outputs.size(); ++i) {
      for (size_t k = i + 1; k < outputs.size(); ++k) {
        if (std::filesystem::absolute(outputs[i]).lexically_normal() ==
            std::filesystem::absolute(outputs[k]).lexically_normal()) {
          throw InputError(outputs[i].string() + ": the same file is named by two outputs");
        }
      }
    }
  }
  if (job.supersampling && (*job.supersampling < 1 || *job.supersampling > 16)) {
    throw InputError("--samples: must be in 1..16, got " + std::to_string(*job.supersampling));
  }
  if (job.strip_rows < 1) throw InputError("--strip-rows: must be at least 1");
  if (job.part) {
    const std::string part = "--part " + render::ToString(*job.part);
    if (Lower(job.output.extension().string()) != ".exr") {
      throw InputError(part + ": -o " + job.output.string() +
                       ": a part file is an OpenEXR (.exr), merged by rayspace merge");
    }
    if (job.layout_map || job.layout_overlay || job.ground_truth || job.export_rays) {
      throw InputError(part +
                       ": renders the image only (no --layout-map, --layout-overlay, "
                       "--ground-truth or --export-rays)");
    }
    if (job.pixel_type && *job.pixel_type != io::PixelType::kFloat) {
      throw InputError(part +
                       ": a part file holds float pixels; give --pixel-type to "
                       "rayspace merge");
    }
  }

  RenderJobResult result;
  nlohmann::json timings;
  // --- Inputs.
  auto start = Clock::now();
  mosaic::Layout layout = mosaic::LoadLayout(job.layout);
  // The flag or the layout's field turns the sampling planes on.
  const bool sampling_planes = job.sampling_planes || layout.sampling_planes;
  // A 3D model (paper sec. 5.1: "render each pixel ... by ray tracing"): no
  // sequence, no light field, no copy path; every pixel is ray traced.
  const std::optional<mosaic::RadianceSpec::Model> model = layout.radiance.model;
  if (model) {
    // Options that need a sequence's source views.
    const std::string what =
        layout.where + ": " + model->Field() + ": the layout ray traces a 3D model";
    if (job.ground_truth) {
      throw InputError("--ground-truth: " + what + ", so the render is that ray-traced image");
    }
    if (job.sampling_planes) {
      throw InputError("--sampling-planes: fitted against the sequence's camera centres; " + what);
    }
    if (job.quality) {
      throw InputError("--quality: chooses light-field settings; " + what);
    }
    if (job.interpolation) {
      throw InputError("--interpolation: reads the sequence's source images; " + what);
    }
    if (job.minification) {
      throw InputError("--minification: reads the sequence's source images; " + what);
    }
  }
  if (job.interpolation) layout.radiance.interpolation = *job.interpolation;
  if (job.minification) layout.radiance.minification = *job.minification;
  std::optional<int> supersampling = job.supersampling;
  if (job.quality) {
    // The layout's speed/accuracy settings from a measured trade table.
    const std::string where = job.trade_table->string();
    const QualityChoice choice =
        ChooseQuality(io::ReadJsonFile(*job.trade_table), *job.quality, job.target_db, where);
    layout = WithCells(layout, choice.config.cell_px);
    layout.radiance.views = choice.config.views;
    layout.radiance.views_auto = false;
    layout.radiance.proxy = choice.config.proxy == lightfield::DepthProxy::kDepthMaps
                                ? mosaic::ProxyChoice::kDepthMaps
                                : mosaic::ProxyChoice::kPlane;
    supersampling = choice.config.supersampling;
    result.summary["quality"] = {{"config", ToJson(choice.config)},
                                 {"measured_psnr_db", choice.psnr_db},
                                 {"measured_seconds", choice.seconds},
                                 {"reason", choice.reason},
                                 {"trade_table", where}};
  }
  calib::Sequence sequence;  // none for a model
  std::optional<ResolvedRadiance> radiance;
  std::unique_ptr<scene::Scene> model_scene;
  if (model) {
    start = Clock::now();
    try {
      model_scene = model->obj.empty() ? scene::MakeBuiltinScene(model->builtin, model->seed)
                                       : scene::LoadObjScene(model->obj);
    } catch (const InputError& error) {
      throw InputError(layout.where + ": " + model->Field() + ": " + error.what());
    }
    timings["scene_build_s"] = SecondsSince(start);
    start = Clock::now();
  } else {
    sequence = calib::LoadSequence(layout.sequence);
    // The plane first: the mesh frame's spacing and the light field share it.
    radiance = ResolveRadiance(&layout, sequence, job.cache_bytes);
  }
  // A part's band and header, before the mesh: a part count above the output's
  // rows fails at once.
  std::optional<render::Band> band;
  if (job.part) {
    nlohmann::json settings = {
        {"samples", supersampling.value_or(layout.supersampling)},
        // Adapted cells: their whole spec, so parts of different tolerances do not merge.
        {"cell_px",
         layout.adaptive_cells ? mosaic::MeshToJson(layout) : nlohmann::json(layout.cell_px)},
        {"views", layout.radiance.views_auto ? nlohmann::json("auto")
                                             : nlohmann::json(layout.radiance.views)},
        {"proxy", static_cast<int>(layout.radiance.proxy)},
        {"sampling_planes", sampling_planes}};
    // Parts of different kernels must not merge (only named when not the default, so
    // that the settings of existing parts are unchanged).
    if (layout.radiance.interpolation != scene::Interpolation::kBilinear) {
      settings["interpolation"] = std::string(ToString(layout.radiance.interpolation));
    }
    if (layout.radiance.minification != scene::Minification::kMip) {
      settings["minification"] = std::string(ToString(layout.radiance.minification));
    }
    std::vector<std::filesystem::path> inputs = {job.layout};
    if (!model) inputs.push_back(layout.sequence);
    if (model && !model->obj.empty()) inputs.push_back(model->obj);
    band = render::PartBand({*job.part, render::HashFiles(inputs), settings.dump()}, layout.height);
  }
  mosaic::MeshBuilder builder(layout, sequence);
  const mosaic::RayMesh& mesh = builder.mesh();
  timings["mesh_s"] = SecondsSince(start);

  // Ground truth needs the synthetic scene the sequence was rendered from.
  std::unique_ptr<scene::Scene> truth;
  std::optional<int> truth_supersampling;  // the sources' (none: the render's)
  if (job.ground_truth) {
    const nlohmann::json& metadata = sequence.metadata;
    const std::string where = layout.sequence.string() + ": metadata";
    if (!metadata.is_object() || !metadata.contains("scene") || !metadata["scene"].is_string()) {
      throw InputError("--ground-truth: " + where +
                       ".scene: missing (only sequences written by `rayspace synth` have a "
                       "scene to ray trace)");
    }
    if (!metadata.contains("seed") || !metadata["seed"].is_number_unsigned()) {
      throw InputError("--ground-truth: " + where + ".seed: missing or not an unsigned integer");
    }
    if (metadata.contains("supersampling") && metadata["supersampling"].is_number_integer()) {
      const int n = metadata["supersampling"].get<int>();
      if (n < 1 || n > 16) {
        throw InputError("--ground-truth: " + where + ".supersampling: expected 1..16, got " +
                         std::to_string(n));
      }
      truth_supersampling = n;
    }
    start = Clock::now();
    truth = scene::LoadSceneByName(metadata["scene"].get<std::string>(),
                                   metadata["seed"].get<uint64_t>());
    timings["scene_build_s"] = SecondsSince(start);
  }

  // --- Tiling check (Table 2) and the layout map.
  start = Clock::now();
  result.tiling = mosaic::CheckTiling(mesh);
  timings["tiling_s"] = SecondsSince(start);
  if (job.fail_on_violations && !result.tiling.violations.empty()) {
    const mosaic::TilingViolation& v = result.tiling.violations.front();
    throw InputError(
        layout.where + ": the tiling has " + std::to_string(result.tiling.violations.size()) +
        " Table 2 violations, the first between triangles " + std::to_string(v.triangle_a) + " (" +
        std::string(glc::ToString(v.type_a)) + ") and " + std::to_string(v.triangle_b) + " (" +
        std::string(glc::ToString(v.type_b)) + ") at pixel (" + std::to_string(v.pixel.x()) + ", " +
        std::to_string(v.pixel.y()) + ")");
  }

  render::RenderOptions options;
  options.supersampling = supersampling.value_or(layout.supersampling);
  options.uncovered_transparent = layout.uncovered_transparent;
  options.uncovered_rgb = layout.uncovered_rgb;
  options.strip_rows = job.strip_rows;
  options.quiet = job.quiet;

  std::optional<lightfield::LightField> light_field;
  if (radiance) {
    light_field.emplace(sequence, radiance->options);
    start = Clock::now();
    ResolveViews(layout, mesh, options.use_copy_path, &*light_field, &*radiance);
    if (radiance->views) timings["views_s"] = SecondsSince(start);
  }
  // The light field, or the model ray traced (no source views: no copy path).
  const scene::RadianceSource& source =
      model_scene ? static_cast<const scene::RadianceSource&>(*model_scene) : *light_field;
  const render::ViewSampler* sampler = light_field ? &*light_field : nullptr;

  if (sampling_planes) {
    start = Clock::now();
    // The scene depth at the vertices: the sequence's depth maps whenever every
    // view has one (estimated maps too, paper sec. 5.2: "align the sampling plane
    // closer to the geometries"), with their unknown pixels left out rather than
    // answered by the plane; the proxy plane only for a sequence without maps.
    const bool all_depth =
        std::all_of(sequence.views.begin(), sequence.views.end(),
                    [](const calib::View& view) { return view.depth.has_value(); });
    std::optional<lightfield::LightField> map_field;
    const scene::RadianceSource* depth_source = &*light_field;
    std::string depth_source_name = "the proxy plane (the sequence has no depth maps)";
    if (all_depth) {
      depth_source_name = radiance->estimated_depth
                              ? "estimated depth maps (unknown pixels left out)"
                              : "depth maps";
      const lightfield::LightFieldOptions& light_options = radiance->options;
      if (light_options.proxy != lightfield::DepthProxy::kDepthMaps ||
          light_options.plane_fallback) {
        lightfield::LightFieldOptions map_options = light_options;
        map_options.proxy = lightfield::DepthProxy::kDepthMaps;
        map_options.plane_fallback = false;
        map_field.emplace(sequence, map_options);
        depth_source = &*map_field;
      }
    }
    const auto depths = mosaic::VertexSceneDepths(mesh, *depth_source);
    const mosaic::SamplingFit fit = mosaic::FitSamplingDepths(
        mesh, depths, mosaic::ReferenceDepth(mesh, sequence), mosaic::SamplingOptions{});
    // The planes are there to reduce the distortion: kept only in the ray-looked-up
    // regions where they do, uniform over the copies and elsewhere.
    const mosaic::RegionalSampling regional =
        mosaic::ApplyWhereTheyHelp(mesh, fit.weights, depths, options.use_copy_path);
    const bool applied = regional.applied_regions > 0;
    if (applied) options.sampling_weights = regional.weights;
    const mosaic::DistortionStats before = mosaic::MeasureDistortion(mesh, {}, depths);
    const mosaic::DistortionStats after = mosaic::MeasureDistortion(mesh, regional.weights, depths);
    // Listed up to kListedRegions (the counts cover them all).
    constexpr size_t kListedRegions = 50;
    nlohmann::json regions = nlohmann::json::array();
    for (const mosaic::RegionSampling& region : regional.regions) {
      if (regions.size() == kListedRegions) break;
      const Eigen::AlignedBox2d& box = region.bounds;
      std::string why = "applied: they reduce the mean within-triangle log distortion here";
      if (region.measured_triangles == 0) {
        why = "not applied: no triangle has a scene depth at its three vertices";
      } else if (!region.applied) {
        why =
            "not applied: they do not reduce the mean within-triangle log distortion here "
            "(uniform sampling)";
      }
      regions.push_back(
          {{"applied", region.applied},
           {"why", why},
           {"triangles", region.triangles.size()},
           {"measured_triangles", region.measured_triangles},
           {"bounds_px", {box.min().x(), box.min().y(), box.max().x(), box.max().y()}},
           {"within_triangle_mean_before", region.within_triangle_mean_before},
           {"within_triangle_mean_fitted", region.within_triangle_mean_fitted},
           {"within_triangle_mean_after", region.within_triangle_mean_after},
           {"within_triangle_log_mean_before", region.within_triangle_log_mean_before},
           {"within_triangle_log_mean_fitted", region.within_triangle_log_mean_fitted},
           {"within_triangle_log_mean_after", region.within_triangle_log_mean_after}});
    }
    nlohmann::json trials = nlohmann::json::array();
    for (const mosaic::SamplingFit::Trial& trial : fit.trials) {
      trials.push_back(
          {{"model", std::string(ToString(trial.model))},
           {"parameters", trial.parameters},
           {"usable", trial.usable},
           {"median_relative_error",
            trial.usable ? nlohmann::json(trial.median_relative_error) : nlohmann::json()},
           {"p90_relative_error",
            trial.usable ? nlohmann::json(trial.p90_relative_error) : nlohmann::json()},
           {"solver", trial.solver_message}});
    }
    result.summary["sampling_planes"] = {
        {"applied", applied},
        {"why", applied ? "applied in the ray-looked-up regions where they reduce the "
                          "within-triangle log distortion (uniform sampling elsewhere)"
                        : "not applied: they reduce the within-triangle log distortion in no "
                          "ray-looked-up region (the image is rendered with uniform sampling)"},
        {"applied_regions", regional.applied_regions},
        {"region_count", regional.regions.size()},
        {"regions", regions},
        {"model", std::string(ToString(fit.model))},
        {"parameters", fit.parameters},
        {"within_tolerance", fit.within_tolerance},
        {"median_relative_error", fit.median_relative_error},
        {"p90_relative_error", fit.p90_relative_error},
        {"trials", trials},
        {"uniform_vertices", regional.uniform_vertices},
        {"depth_source", depth_source_name},
        {"vertices_with_depth", fit.vertices_with_depth},
        {"reference_z", fit.reference_z},
        {"median_vertex_depth", MedianDepth(depths)},
        {"log_scale_stddev_before", before.log_scale_stddev},
        {"log_scale_stddev_after", after.log_scale_stddev},
        {"within_triangle_mean_before", before.within_triangle_mean},
        {"within_triangle_mean_after", after.within_triangle_mean},
        {"within_triangle_log_mean_before", before.within_triangle_log_mean},
        {"within_triangle_log_mean_after", after.within_triangle_log_mean},
        {"within_triangle_max_before", before.within_triangle_max},
        {"within_triangle_max_after", after.within_triangle_max}};
    if (!fit.within_tolerance) {
      radiance->warnings.push_back("sampling planes: no model meets the tolerances (chosen: " +
                                   std::string(ToString(fit.model)) +
                                   ", 90th-percentile depth error " +
                                   std::to_string(fit.p90_relative_error) + ")");
    }
    timings["sampling_fit_s"] = SecondsSince(start);
  }
  // Every output is written to a temporary beside it and renamed into place only
  // when all of them are complete: a failed or interrupted render leaves every
  // earlier output as it was.
  io::OutputGroup outputs;
  if (job.layout_map) {
    io::WriteImage(outputs.Staged(*job.layout_map),
                   mosaic::DrawLayoutMap(mesh, result.tiling, job.layout_map_colours),
                   io::PixelType::kUint8);
  }
  // With a truth, both renders are also kept whole in memory for the accuracy.
  struct Whole {
    cv::Mat rgba, coverage;
  };
  auto keep = [&mesh](Whole* whole) {
    whole->rgba = cv::Mat(mesh.height, mesh.width, CV_32FC4);
    whole->coverage = cv::Mat(mesh.height, mesh.width, CV_32FC2);
    return [whole](int row_begin, const render::RenderResult& strip) {
      const cv::Range rows(row_begin, row_begin + strip.rgba.rows);
      strip.rgba.copyTo(whole->rgba.rowRange(rows));
      strip.coverage.copyTo(whole->coverage.rowRange(rows));
    };
  };
  Whole panorama_image, truth_image;
  if (truth) options.export_coverage = true;
  // The layout overlay's background: the render as 8-bit RGB over white.
  cv::Mat picture;
  if (job.layout_overlay) picture = cv::Mat(mesh.height, mesh.width, CV_8UC3);
  start = Clock::now();
  render::RenderFiles files;
  files.image = outputs.Staged(job.output);
  files.image_type = job.pixel_type;
  if (job.export_rays) files.rays = outputs.Staged(*job.export_rays);
  std::function<void(int, const render::RenderResult&)> keep_panorama;
  if (truth) keep_panorama = keep(&panorama_image);
  if (truth || job.layout_overlay) {
    files.on_strip = [&](int row_begin, const render::RenderResult& strip) {
      if (keep_panorama) keep_panorama(row_begin, strip);
      if (!picture.empty()) {
        OverWhiteRgb8(strip.rgba, picture.rowRange(row_begin, row_begin + strip.rgba.rows));
      }
    };
  }
  if (band) {
    files.image_type = io::PixelType::kFloat;
    files.band = band;
    result.summary["part"] = {{"part", render::ToString(*job.part)},
                              {"rows", {band->y_begin, band->y_end}}};
  }
  result.panorama = render::RenderToFiles(mesh, source, sampler, options, files);
  timings["render_s"] = SecondsSince(start);
  if (job.layout_overlay) {
    io::WriteImage(outputs.Staged(*job.layout_overlay),
                   mosaic::DrawLayoutOverlay(mesh, result.tiling, picture, job.layout_map_colours),
                   io::PixelType::kUint8);
  }
  if (truth) {
    start = Clock::now();
    render::RenderFiles truth_files;
    truth_files.image = outputs.Staged(*job.ground_truth);
    truth_files.image_type = job.pixel_type;
    truth_files.on_strip = keep(&truth_image);
    render::RenderOptions truth_options = options;
    truth_options.supersampling = truth_supersampling.value_or(options.supersampling);
    result.ground_truth = render::RenderToFiles(mesh, *truth, nullptr, truth_options, truth_files);
    timings["ground_truth_s"] = SecondsSince(start);
    start = Clock::now();
    result.accuracy = MeasureAccuracy(panorama_image.rgba, panorama_image.coverage,
                                      truth_image.rgba, truth_image.coverage,
                                      LabelPixels(mesh, result.tiling, options.use_copy_path));
    nlohmann::json accuracy = ToJson(*result.accuracy);
    accuracy["truth"] = {{"scene", sequence.metadata["scene"]},
                         {"seed", sequence.metadata["seed"]},
                         {"supersampling", truth_options.supersampling},
                         {"rays", "the panorama's own rays (same mesh), ray traced"}};
    result.summary["accuracy"] = accuracy;
    timings["accuracy_s"] = SecondsSince(start);
  }
  outputs.Commit();

  result.summary["output"] = {{"width", mesh.width}, {"height", mesh.height}};
  result.summary["mesh"] = {
      {"cell_px", mesh.cell_px > 0 ? nlohmann::json(mesh.cell_px) : nlohmann::json("auto")},
      {"triangles", mesh.triangles.size()},
      {"covered_vertices", builder.stats().covered_vertices},
      {"blended_vertices", builder.stats().blended_vertices}};
  if (const mosaic::CellAdaptation* adaptation = builder.adaptation()) {
    result.summary["mesh"]["adaptive"] = AdaptationJson(*adaptation);
  }
  result.summary["tiling"] = mosaic::TilingReportToJson(result.tiling, 20);
  result.summary["panorama"] = StatsJson(result.panorama);
  if (result.ground_truth) result.summary["ground_truth"] = StatsJson(*result.ground_truth);
  if (model) {
    result.summary["radiance"] = {
        {"ray_traced", model->obj.empty()
                           ? nlohmann::json{{"builtin", model->builtin}, {"seed", model->seed}}
                           : nlohmann::json{{"model", model->obj.string()}}},
        {"triangles", model_scene->TriangleCount()}};
  } else {
    result.summary["proxy"] = RadianceReport(*radiance, light_field->Stats());
    if (!radiance->warnings.empty()) result.summary["warnings"] = radiance->warnings;
    result.summary["views_per_ray"] = radiance->options.views;
    result.summary["interpolation"] = std::string(ToString(radiance->options.interpolation));
    result.summary["minification"] = std::string(ToString(radiance->options.minification));
  }
  result.summary["supersampling"] = options.supersampling;
  result.summary["timings"] = timings;
  if (job.report) io::WriteJsonFileAtomic(*job.report, result.summary);
  return result;
}

}  // namespace rayspace::apps

#include "apps/animation.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "apps/radiance_options.h"
#include "base/error.h"
#include "base/stopwatch.h"
#include "mosaic/io/layout_map.h"
#include "mosaic/io/tiling_report_json.h"
#include "mosaic/io/layout_json.h"
#include "calib/camera.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "io/progress.h"
#include "lightfield/light_field.h"
#include "mosaic/ray_mesh.h"
#include "render/tiler.h"
#include "mosaic/tiling_check.h"

namespace rayspace::apps {
namespace {

// The pattern's one %d / %0Nd: position, length and zero-padded width.
struct PatternField {
  size_t position = 0, length = 0;
  int width = 0;
};

std::optional<PatternField> ParsePattern(const std::string& pattern, std::string* why) {
  std::optional<PatternField> field;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    size_t k = i + 1;
    int width = 0;
    if (k < pattern.size() && pattern[k] == '0') {
      ++k;
      while (k < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[k]))) {
        width = width * 10 + (pattern[k] - '0');
        if (width > 9) {
          *why = "zero-padded width above 9";
          return std::nullopt;
        }
        ++k;
      }
    }
    if (k >= pattern.size() || pattern[k] != 'd') {
      *why = "expected %d or %0Nd after '%'";
      return std::nullopt;
    }
    if (field) {
      *why = "more than one %d";
      return std::nullopt;
    }
    field = PatternField{i, k + 1 - i, width};
    i = k;
  }
  if (!field) *why = "expected one %d or %0Nd for the frame number";
  return field;
}

void CheckPattern(const std::string& pattern, const std::string& where) {
  std::string why;
  if (pattern.empty()) throw InputError(where + ": empty");
  if (pattern.find('/') != std::string::npos || pattern.find('\\') != std::string::npos) {
    throw InputError(where + ": \"" + pattern + "\": must be a file name (no folders)");
  }
  if (!ParsePattern(pattern, &why)) throw InputError(where + ": \"" + pattern + "\": " + why);
  const std::string extension = std::filesystem::path(FrameFileName(pattern, 0)).extension();
  std::string lower = extension;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (lower != ".png") {
    throw InputError(where + ": \"" + pattern + "\": frames are PNG files; end it in .png");
  }
}

// The anchor's pixel in `camera`, inside the image; InputError naming `where` otherwise.
Eigen::Vector2d AnchorPixel(const calib::Camera& camera, const Eigen::Vector3d& anchor,
                            const std::string& where, const std::string& view_name) {
  const std::optional<Eigen::Vector2d> pixel = calib::WorldToPixel(camera, anchor);
  if (!pixel) {
    throw InputError(where + ": the anchor is behind or outside " + view_name);
  }
  return *pixel;
}

// "FILE: key" for a top-level field of the spec (the layout's error style).
std::string Top(std::string_view where, std::string_view key) {
  return std::string(where) + ": " + std::string(key);
}

}  // namespace

std::string FrameFileName(const std::string& pattern, int frame) {
  std::string why;
  const std::optional<PatternField> field = ParsePattern(pattern, &why);
  RAYSPACE_CHECK(field.has_value(), "bad frame pattern " + pattern + ": " + why);
  std::string number = std::to_string(frame);
  if (static_cast<int>(number.size()) < field->width) {
    number.insert(0, field->width - number.size(), '0');
  }
  return pattern.substr(0, field->position) + number +
         pattern.substr(field->position + field->length);
}

AnimationSpec AnimationSpecFromJson(const nlohmann::json& json,
                                    const std::filesystem::path& base_dir,
                                    std::string_view where_view) {
  const std::string where(where_view);
  AnimationSpec spec;
  spec.where = where;
  if (!json.is_object()) throw InputError(where + ": expected a JSON object");
  const int version =
      io::RequireInt(io::RequireField(json, "version", where), Top(where, "version"));
  if (version != kAnimationVersion) {
    throw InputError(Top(where, "version") + ": unsupported version " +
                     std::to_string(version) + " (expected " +
                     std::to_string(kAnimationVersion) + ")");
  }
  const std::string layout = io::RequireString(io::RequireField(json, "layout", where),
                                               Top(where, "layout"));
  if (layout.empty()) throw InputError(Top(where, "layout") + ": empty path");
  spec.layout = std::filesystem::absolute(base_dir / layout).lexically_normal();

  spec.frame_count =
      io::RequireInt(io::RequireField(json, "frames", where), Top(where, "frames"));
  if (spec.frame_count < 1) {
    throw InputError(Top(where, "frames") + ": must be at least 1, got " +
                     std::to_string(spec.frame_count));
  }
  if (spec.frame_count > 100000) {
    throw InputError(Top(where, "frames") + ": at most 100000, got " +
                     std::to_string(spec.frame_count));
  }
  if (const nlohmann::json* output = io::OptionalField(json, "output", where)) {
    spec.output_pattern = io::RequireString(*output, Top(where, "output"));
  }
  CheckPattern(spec.output_pattern, Top(where, "output"));

  const std::string animate_where = Top(where, "animate");
  const nlohmann::json& animate =
      io::RequireArray(io::RequireField(json, "animate", where), animate_where);
  if (animate.empty()) throw InputError(animate_where + ": expected at least one fragment");
  std::set<std::string> names;
  for (size_t i = 0; i < animate.size(); ++i) {
    const std::string entry_where = io::IndexName(animate_where, i);
    const nlohmann::json& entry = animate[i];
    FragmentSweep sweep;
    sweep.fragment = io::RequireString(io::RequireField(entry, "fragment", entry_where),
                                       io::FieldName(entry_where, "fragment"));
    if (!names.insert(sweep.fragment).second) {
      throw InputError(io::FieldName(entry_where, "fragment") + ": \"" + sweep.fragment +
                       "\" is animated twice");
    }
    const std::string views_where = io::FieldName(entry_where, "views");
    const nlohmann::json& views =
        io::RequireArray(io::RequireField(entry, "views", entry_where), views_where, 2);
    sweep.from_view = io::RequireInt(views[0], io::IndexName(views_where, 0));
    sweep.to_view = io::RequireInt(views[1], io::IndexName(views_where, 1));
    if (const nlohmann::json* motion = io::OptionalField(entry, "motion", entry_where)) {
      const std::string name = io::RequireString(*motion, io::FieldName(entry_where, "motion"));
      if (name == "ping_pong") {
        sweep.motion = SweepMotion::kPingPong;
      } else if (name == "once") {
        sweep.motion = SweepMotion::kOnce;
      } else {
        throw InputError(io::FieldName(entry_where, "motion") + ": unknown motion \"" + name +
                         "\" (expected \"ping_pong\" or \"once\")");
      }
    }
    if (const nlohmann::json* anchor = io::OptionalField(entry, "anchor", entry_where)) {
      const std::string anchor_where = io::FieldName(entry_where, "anchor");
      io::RequireArray(*anchor, anchor_where, 3);
      Eigen::Vector3d point;
      for (int k = 0; k < 3; ++k) {
        point[k] = io::RequireFiniteNumber((*anchor)[k], io::IndexName(anchor_where, k));
      }
      sweep.anchor = point;
    }
    spec.sweeps.push_back(sweep);
  }
  return spec;
}

AnimationSpec LoadAnimationSpec(const std::filesystem::path& file) {
  const nlohmann::json json = io::ReadJsonFile(file);
  return AnimationSpecFromJson(json, std::filesystem::absolute(file).parent_path(),
                               file.string());
}

int SweepView(const FragmentSweep& sweep, int frame, int frame_count) {
  RAYSPACE_CHECK(frame_count >= 1 && frame >= 0 && frame < frame_count, "frame out of range");
  double t = 0;
  if (sweep.motion == SweepMotion::kOnce) {
    t = frame_count == 1 ? 0.0 : static_cast<double>(frame) / (frame_count - 1);
  } else {
    t = 1.0 - std::abs(1.0 - 2.0 * frame / frame_count);
  }
  return sweep.from_view +
         static_cast<int>(std::lround(t * (sweep.to_view - sweep.from_view)));
}

ResolvedAnimation ResolveAnimation(const AnimationSpec& spec) {
  ResolvedAnimation result;
  result.spec = spec;
  const std::string layout_where = Top(spec.where, "layout");
  if (!std::filesystem::is_regular_file(spec.layout)) {
    throw InputError(layout_where + ": " + spec.layout.string() + ": no such file");
  }
  result.base = mosaic::LoadLayout(spec.layout);
  result.sequence = calib::LoadSequence(result.base.sequence);
  const int view_count = static_cast<int>(result.sequence.views.size());
  for (size_t i = 0; i < spec.sweeps.size(); ++i) {
    const FragmentSweep& sweep = spec.sweeps[i];
    const std::string entry_where = io::IndexName(Top(spec.where, "animate"), i);
    int index = -1;
    for (size_t f = 0; f < result.base.fragments.size(); ++f) {
      if (result.base.fragments[f].name == sweep.fragment) index = static_cast<int>(f);
    }
    if (index < 0) {
      std::string known;
      for (const mosaic::FragmentSpec& f : result.base.fragments) {
        known += (known.empty() ? "" : ", ") + f.name;
      }
      throw InputError(io::FieldName(entry_where, "fragment") + ": no fragment named \"" +
                       sweep.fragment + "\" in " + result.base.where + " (it has " + known + ")");
    }
    const mosaic::FragmentSpec& fragment = result.base.fragments[index];
    if (fragment.kind != mosaic::FragmentKind::kView) {
      throw InputError(io::FieldName(entry_where, "fragment") + ": \"" + sweep.fragment +
                       "\" is a " + std::string(ToString(fragment.kind)) +
                       " fragment; only source-view fragments can sweep views");
    }
    const std::string views_where = io::FieldName(entry_where, "views");
    for (int k = 0; k < 2; ++k) {
      const int view = k == 0 ? sweep.from_view : sweep.to_view;
      if (view < 0 || view >= view_count) {
        throw InputError(io::IndexName(views_where, k) + ": view index " +
                         std::to_string(view) + " out of range 0.." +
                         std::to_string(view_count - 1) + " of " +
                         result.base.sequence.string());
      }
    }
    if (sweep.anchor) {
      const auto base_view = std::find_if(
          result.sequence.views.begin(), result.sequence.views.end(),
          [&](const calib::View& v) { return v.id == fragment.view; });
      if (base_view == result.sequence.views.end()) {
        throw InputError(result.base.where + ": fragments[" + std::to_string(index) +
                         "].source.view: unknown view \"" + fragment.view + "\"");
      }
      const std::string anchor_where = io::FieldName(entry_where, "anchor");
      AnchorPixel(base_view->camera, *sweep.anchor, anchor_where,
                  "the base view " + fragment.view);
      const int lo = std::min(sweep.from_view, sweep.to_view);
      const int hi = std::max(sweep.from_view, sweep.to_view);
      for (int v = lo; v <= hi; ++v) {
        AnchorPixel(result.sequence.views[v].camera, *sweep.anchor, anchor_where,
                    "view " + std::to_string(v));
      }
    }
    result.fragment_index.push_back(index);
  }
  return result;
}

std::vector<int> FrameViews(const ResolvedAnimation& animation, int frame) {
  std::vector<int> views;
  for (const FragmentSweep& sweep : animation.spec.sweeps) {
    views.push_back(SweepView(sweep, frame, animation.spec.frame_count));
  }
  return views;
}

mosaic::Layout FrameLayout(const ResolvedAnimation& animation, int frame) {
  mosaic::Layout layout = animation.base;
  layout.where = animation.spec.where + ": frame " + std::to_string(frame) + " of " +
                 animation.base.where;
  const std::vector<int> views = FrameViews(animation, frame);
  for (size_t i = 0; i < views.size(); ++i) {
    const FragmentSweep& sweep = animation.spec.sweeps[i];
    mosaic::FragmentSpec& fragment = layout.fragments[animation.fragment_index[i]];
    const calib::View& view = animation.sequence.views[views[i]];
    if (sweep.anchor) {
      const auto base_view = std::find_if(
          animation.sequence.views.begin(), animation.sequence.views.end(),
          [&](const calib::View& v) { return v.id == fragment.view; });
      RAYSPACE_CHECK(base_view != animation.sequence.views.end(), "resolved view vanished");
      const std::string where = io::FieldName(
          io::IndexName(Top(animation.spec.where, "animate"), i), "anchor");
      const Eigen::Vector2d p0 = AnchorPixel(base_view->camera, *sweep.anchor, where, "base view");
      const Eigen::Vector2d pv = AnchorPixel(view.camera, *sweep.anchor, where, "view");
      const Eigen::Vector2d shift = pv - p0;
      fragment.output_from_fragment =
          fragment.output_from_fragment * Eigen::Translation2d(-shift);
      if (fragment.crop.empty()) {
        const double w = view.camera.width, h = view.camera.height;
        fragment.crop = {{-0.5, -0.5}, {w - 0.5, -0.5}, {w - 0.5, h - 0.5}, {-0.5, h - 0.5}};
      }
      // Keep the crop inside the view (ResolveFragment rejects crops outside
      // the fragment): clamp the translated polygon to the image rectangle.
      const double w = view.camera.width, h = view.camera.height;
      for (Eigen::Vector2d& point : fragment.crop) {
        point += shift;
        point.x() = std::clamp(point.x(), -0.5, w - 0.5);
        point.y() = std::clamp(point.y(), -0.5, h - 0.5);
      }
    }
    fragment.view = view.id;
  }
  return layout;
}

nlohmann::json RunAnimation(const AnimationJob& job) {
  // --- Output folder policy first.
  if (job.output_dir.empty()) throw InputError("-o: an output directory is required");
  const std::filesystem::path output_dir = std::filesystem::absolute(job.output_dir).lexically_normal();
  {
    std::error_code error;
    const auto status = std::filesystem::status(output_dir, error);
    if (std::filesystem::exists(status)) {
      if (!std::filesystem::is_directory(status)) {
        throw InputError("-o " + job.output_dir.string() + ": exists and is not a directory");
      }
      if (!job.force && !std::filesystem::is_empty(output_dir, error)) {
        throw InputError("-o " + job.output_dir.string() +
                         ": directory is not empty (use --force to write into it)");
      }
    }
  }

  // --- Every frame's mesh and tiling check before anything is written.
  auto start = Clock::now();
  const AnimationSpec spec = LoadAnimationSpec(job.spec);
  ResolvedAnimation animation = ResolveAnimation(spec);
  // The plane first: every frame's mesh frame and the light field share it.
  const ResolvedRadiance radiance =
      ResolveRadiance(&animation.base, animation.sequence, job.cache_bytes);
  const lightfield::LightFieldOptions& light_options = radiance.options;
  struct Frame {
    mosaic::RayMesh mesh;
    mosaic::MeshStats stats;
    mosaic::TilingReport tiling;
    std::vector<int> views;
    double mesh_s = 0;
  };
  std::vector<Frame> frames(spec.frame_count);
  for (int f = 0; f < spec.frame_count; ++f) {
    const auto frame_start = Clock::now();
    const mosaic::Layout layout = FrameLayout(animation, f);
    mosaic::MeshBuilder builder(layout, animation.sequence);
    frames[f].mesh = builder.mesh();
    frames[f].stats = builder.stats();
    frames[f].tiling = mosaic::CheckTiling(frames[f].mesh);
    frames[f].views = FrameViews(animation, f);
    frames[f].mesh_s = SecondsSince(frame_start);
  }

  const lightfield::LightField light_field(animation.sequence, light_options);
  const double prepare_s = SecondsSince(start);

  render::RenderOptions options;
  options.supersampling = animation.base.supersampling;
  options.uncovered_transparent = animation.base.uncovered_transparent;
  options.uncovered_rgb = animation.base.uncovered_rgb;
  options.quiet = true;  // one bar for the whole animation below

  // --- Render into a staging folder next to the destination.
  const std::filesystem::path staging =
      output_dir.parent_path() /
      ("." + output_dir.filename().string() + ".partial-" + std::to_string(::getpid()));
  // Removed by the signal handler if the run is interrupted.
  const io::InterruptCleanup staging_cleanup(staging, io::InterruptCleanup::Kind::kTree);
  std::filesystem::remove_all(staging);
  io::EnsureDirectory(staging);
  nlohmann::json report;
  try {
    start = Clock::now();
    nlohmann::json frames_list = nlohmann::json::array();
    int64_t violations_total = 0;
    io::Progress progress("animate", spec.frame_count, job.quiet);
    for (int f = 0; f < spec.frame_count; ++f) {
      const auto frame_start = Clock::now();
      const Frame& frame = frames[f];
      // An opaque "uncovered" colour in the layout also fills rays the light field
      // does not see (the tiler composites over it), so the frames are opaque.
      const render::RenderResult render = render::Render(frame.mesh, light_field, &light_field, options);
      const std::string name = FrameFileName(spec.output_pattern, f);
      io::WriteImage(staging / name, render.rgba, io::PixelType::kUint8);
      const double render_s = SecondsSince(frame_start);
      nlohmann::json views = nlohmann::json::object();
      for (size_t i = 0; i < spec.sweeps.size(); ++i) {
        views[spec.sweeps[i].fragment] = frame.views[i];
      }
      violations_total += static_cast<int64_t>(frame.tiling.violations.size());
      frames_list.push_back(
          {{"frame", f},
           {"file", name},
           {"views", views},
           {"seconds", render_s + frame.mesh_s},
           {"mesh_seconds", frame.mesh_s},
           {"render_seconds", render_s},
           {"mesh",
            {{"ray_evaluations", frame.stats.ray_evaluations},
             {"covered_vertices", frame.stats.covered_vertices},
             {"blended_vertices", frame.stats.blended_vertices},
             {"triangles", frame.mesh.triangles.size()}}},
           {"render",
            {{"copy_pixels", render.stats.copy_pixels},
             {"ray_pixels", render.stats.ray_pixels},
             {"uncovered_pixels", render.stats.uncovered_pixels}}},
           {"tiling", mosaic::TilingReportToJson(frame.tiling, 10)}});
      progress.Advance();
    }
    const double render_s = SecondsSince(start);
    report["version"] = kAnimationVersion;
    report["spec"] = std::filesystem::absolute(job.spec).lexically_normal().string();
    report["layout"] = spec.layout.string();
    report["sequence"] = animation.base.sequence.string();
    report["frames"] = spec.frame_count;
    report["output"] = {{"width", animation.base.width}, {"height", animation.base.height}};
    report["mesh_update"] = "rebuild";
    report["proxy"] = RadianceReport(radiance, light_field.Stats());
    if (!radiance.warnings.empty()) report["warnings"] = radiance.warnings;
    report["violations_total"] = violations_total;
    report["frames_list"] = frames_list;
    report["timings"] = {{"prepare_s", prepare_s},
                         {"render_s", render_s},
                         {"seconds_per_frame", render_s / spec.frame_count}};
    io::WriteJsonFileAtomic(staging / "report.json", report);

    // --- Move into place (same filesystem: renames). A new or empty output
    // folder is replaced by the staging folder in one rename, which fails if
    // another run filled the folder meanwhile: of two runs into one new folder,
    // one refuses. With --force the frames are renamed in one by one.
    std::error_code error;
    const bool replace_whole = !std::filesystem::exists(output_dir, error) ||
                               std::filesystem::is_empty(output_dir, error);
    if (replace_whole) {
      std::filesystem::rename(staging, output_dir, error);
      if (error) {
        throw InputError("-o " + job.output_dir.string() +
                         ": another run wrote into this directory meanwhile (" +
                         error.message() + ")");
      }
    } else {
      io::EnsureDirectory(output_dir);
      for (int f = 0; f < spec.frame_count; ++f) {
        const std::string name = FrameFileName(spec.output_pattern, f);
        std::filesystem::rename(staging / name, output_dir / name);
      }
      std::filesystem::rename(staging / "report.json", output_dir / "report.json");
      std::filesystem::remove_all(staging);
    }
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove_all(staging, ignored);
    throw;
  }
  return report;
}

}  // namespace rayspace::apps

#include "apps/animation.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>

#include "apps/part_records.h"
#include "apps/radiance_options.h"
#include "base/error.h"
#include "base/stopwatch.h"
#include "calib/camera.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "io/progress.h"
#include "lightfield/light_field.h"
#include "mosaic/io/layout_json.h"
#include "mosaic/io/layout_map.h"
#include "mosaic/io/tiling_report_json.h"
#include "mosaic/ray_mesh.h"
#include "mosaic/tiling_check.h"
#include "render/tiler.h"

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

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

void CheckPattern(const std::string& pattern, const std::string& where) {
  std::string why;
  if (pattern.empty()) throw InputError(where + ": empty");
  if (pattern.find('/') != std::string::npos || pattern.find('\\') != std::string::npos) {
    throw InputError(where + ": \"" + pattern + "\": must be a file name (no folders)");
  }
  if (!ParsePattern(pattern, &why)) throw InputError(where + ": \"" + pattern + "\": " + why);
  const std::string extension = std::filesystem::path(FrameFileName(pattern, 0)).extension();
  if (Lower(extension) != ".png") {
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

std::string JsonNumber(double value) { return nlohmann::json(value).dump(); }

// A frame rate: finite and in (0, 1000]; InputError naming `where` otherwise.
double CheckFps(double fps, const std::string& where) {
  if (!std::isfinite(fps) || fps <= 0 || fps > 1000) {
    std::ostringstream text;
    text << fps;
    throw InputError(where + ": expected a frame rate in (0, 1000] frames per second, got " +
                     text.str());
  }
  return fps;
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
    throw InputError(Top(where, "version") + ": unsupported version " + std::to_string(version) +
                     " (expected " + std::to_string(kAnimationVersion) + ")");
  }
  const std::string layout =
      io::RequireString(io::RequireField(json, "layout", where), Top(where, "layout"));
  if (layout.empty()) throw InputError(Top(where, "layout") + ": empty path");
  spec.layout = std::filesystem::absolute(base_dir / layout).lexically_normal();

  spec.frame_count = io::RequireInt(io::RequireField(json, "frames", where), Top(where, "frames"));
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
  if (const nlohmann::json* fps = io::OptionalField(json, "fps", where)) {
    spec.fps = CheckFps(io::RequireFiniteNumber(*fps, Top(where, "fps")), Top(where, "fps"));
  }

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
    if (const nlohmann::json* phase = io::OptionalField(entry, "phase", entry_where)) {
      const std::string phase_where = io::FieldName(entry_where, "phase");
      sweep.phase = io::RequireFiniteNumber(*phase, phase_where);
      if (!(sweep.phase >= 0 && sweep.phase < 1)) {
        throw InputError(phase_where + ": must be in [0, 1), got " + JsonNumber(sweep.phase));
      }
      if (sweep.motion != SweepMotion::kPingPong) {
        throw InputError(phase_where + ": only a \"ping_pong\" motion has a phase");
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
  return AnimationSpecFromJson(json, std::filesystem::absolute(file).parent_path(), file.string());
}

int SweepView(const FragmentSweep& sweep, int frame, int frame_count) {
  RAYSPACE_CHECK(frame_count >= 1 && frame >= 0 && frame < frame_count, "frame out of range");
  double t = 0;
  if (sweep.motion == SweepMotion::kOnce) {
    t = frame_count == 1 ? 0.0 : static_cast<double>(frame) / (frame_count - 1);
  } else {
    double x = static_cast<double>(frame) / frame_count + sweep.phase;
    x -= std::floor(x);
    t = 1.0 - std::abs(1.0 - 2.0 * x);
  }
  // Halves round away from zero, also when t carries rounding noise (1e-9 is far
  // below a view step), so a ping-pong loop passes each view the same way back.
  const double steps = t * (sweep.to_view - sweep.from_view);
  const double rounded = std::floor(std::abs(steps) + 0.5 + 1e-9);
  return sweep.from_view + static_cast<int>(steps < 0 ? -rounded : rounded);
}

ResolvedAnimation ResolveAnimation(const AnimationSpec& spec) {
  ResolvedAnimation result;
  result.spec = spec;
  const std::string layout_where = Top(spec.where, "layout");
  if (!std::filesystem::is_regular_file(spec.layout)) {
    throw InputError(layout_where + ": " + spec.layout.string() + ": no such file");
  }
  result.base = mosaic::LoadLayout(spec.layout);
  if (const auto& model = result.base.radiance.model) {
    throw InputError(layout_where + ": " + spec.layout.string() + ": " + model->Field() +
                     ": the layout ray traces a 3D model; animate moves view fragments through "
                     "the views of a sequence");
  }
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
        throw InputError(io::IndexName(views_where, k) + ": view index " + std::to_string(view) +
                         " out of range 0.." + std::to_string(view_count - 1) + " of " +
                         result.base.sequence.string());
      }
    }
    if (sweep.anchor) {
      const auto base_view =
          std::find_if(result.sequence.views.begin(), result.sequence.views.end(),
                       [&](const calib::View& v) { return v.id == fragment.view; });
      if (base_view == result.sequence.views.end()) {
        throw InputError(result.base.where + ": fragments[" + std::to_string(index) +
                         "].source.view: unknown view \"" + fragment.view + "\"");
      }
      const std::string anchor_where = io::FieldName(entry_where, "anchor");
      AnchorPixel(base_view->camera, *sweep.anchor, anchor_where, "the base view " + fragment.view);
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
  layout.where =
      animation.spec.where + ": frame " + std::to_string(frame) + " of " + animation.base.where;
  const std::vector<int> views = FrameViews(animation, frame);
  for (size_t i = 0; i < views.size(); ++i) {
    const FragmentSweep& sweep = animation.spec.sweeps[i];
    mosaic::FragmentSpec& fragment = layout.fragments[animation.fragment_index[i]];
    const calib::View& view = animation.sequence.views[views[i]];
    if (sweep.anchor) {
      const auto base_view =
          std::find_if(animation.sequence.views.begin(), animation.sequence.views.end(),
                       [&](const calib::View& v) { return v.id == fragment.view; });
      RAYSPACE_CHECK(base_view != animation.sequence.views.end(), "resolved view vanished");
      const std::string where =
          io::FieldName(io::IndexName(Top(animation.spec.where, "animate"), i), "anchor");
      const Eigen::Vector2d p0 = AnchorPixel(base_view->camera, *sweep.anchor, where, "base view");
      const Eigen::Vector2d pv = AnchorPixel(view.camera, *sweep.anchor, where, "view");
      const Eigen::Vector2d shift = pv - p0;
      fragment.output_from_fragment = fragment.output_from_fragment * Eigen::Translation2d(-shift);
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

cv::Mat ContactSheet(const std::vector<cv::Mat>& frames) {
  RAYSPACE_CHECK(!frames.empty(), "contact sheet of no frames");
  constexpr int kGap = 4;
  const int count = static_cast<int>(frames.size());
  const int width = frames[0].cols, height = frames[0].rows;
  const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(count))));
  const int rows = (count + columns - 1) / columns;
  const double scale = std::min(1.0, 1600.0 / (static_cast<double>(columns) * width));
  const int thumb_w = std::max(1, static_cast<int>(std::lround(width * scale)));
  const int thumb_h = std::max(1, static_cast<int>(std::lround(height * scale)));
  cv::Mat sheet(rows * thumb_h + (rows + 1) * kGap, columns * thumb_w + (columns + 1) * kGap,
                CV_8UC3, cv::Scalar::all(255));
  for (int f = 0; f < count; ++f) {
    RAYSPACE_CHECK(
        frames[f].type() == CV_8UC3 && frames[f].cols == width && frames[f].rows == height,
        "contact sheet frames must be 8-bit RGB of one size");
    const cv::Rect cell(kGap + (f % columns) * (thumb_w + kGap),
                        kGap + (f / columns) * (thumb_h + kGap), thumb_w, thumb_h);
    if (scale == 1.0) {
      frames[f].copyTo(sheet(cell));
    } else {
      cv::Mat thumb;
      cv::resize(frames[f], thumb, cv::Size(thumb_w, thumb_h), 0, 0, cv::INTER_AREA);
      thumb.copyTo(sheet(cell));
    }
  }
  return sheet;
}

namespace {

// An optional output file of the run (video, contact sheet): where it goes and
// where it is written first.
struct ExtraOutput {
  std::filesystem::path destination;  // absolute
  std::filesystem::path staged;       // written here, renamed at the end
  bool in_output_dir = false;         // staged inside the frames' staging folder
};

// Checks an optional output's path (`option` names it in errors): its extension,
// its folder (the output folder, or an existing writable one), no directory in
// the way, no existing file unless force.
std::optional<ExtraOutput> CheckExtraOutput(const std::filesystem::path& given,
                                            const std::string& option, const std::string& extension,
                                            const std::filesystem::path& output_dir, bool force) {
  if (given.empty()) return std::nullopt;
  const std::string where = option + " " + given.string();
  if (Lower(given.extension().string()) != extension) {
    throw InputError(where + ": unsupported extension \"" + given.extension().string() +
                     "\" (expected " + extension + ")");
  }
  ExtraOutput out;
  out.destination = std::filesystem::absolute(given).lexically_normal();
  out.in_output_dir = out.destination.parent_path() == output_dir;
  std::error_code error;
  const auto status = std::filesystem::status(out.destination, error);
  if (std::filesystem::is_directory(status)) throw InputError(where + ": is a directory");
  if (std::filesystem::exists(status) && !force) {
    throw InputError(where + ": exists (use --force to overwrite it)");
  }
  if (!out.in_output_dir) {
    const std::filesystem::path folder = out.destination.parent_path();
    if (!std::filesystem::is_directory(folder, error)) {
      throw InputError(where + ": folder " + folder.string() + " does not exist");
    }
    if (::access(folder.c_str(), W_OK | X_OK) != 0) {
      throw InputError(where + ": folder " + folder.string() + " is not writable");
    }
  }
  return out;
}

// An 8-bit RGB(A) frame as 8-bit RGB, transparent pixels composited over black.
cv::Mat OpaqueRgb(const cv::Mat& frame) {
  if (frame.channels() == 3) return frame;
  RAYSPACE_CHECK(frame.type() == CV_8UC4, "frames are 8-bit RGB or RGBA");
  cv::Mat rgb(frame.size(), CV_8UC3);
  for (int y = 0; y < frame.rows; ++y) {
    const cv::Vec4b* in = frame.ptr<cv::Vec4b>(y);
    cv::Vec3b* out = rgb.ptr<cv::Vec3b>(y);
    for (int x = 0; x < frame.cols; ++x) {
      const int alpha = in[x][3];
      for (int c = 0; c < 3; ++c) out[x][c] = static_cast<uchar>((in[x][c] * alpha + 127) / 255);
    }
  }
  return rgb;
}

// One line per frame when stderr is not a terminal (logs, CI); the terminal gets
// the io::Progress bar instead.
bool FrameLinesWanted(bool quiet) {
  return !quiet && !io::Progress::GloballyQuiet() && ::isatty(STDERR_FILENO) != 1;
}

// The output folder, absolute, checked against the policy of a whole run: new, or
// an empty directory (any directory with force).
std::filesystem::path CheckOutputDir(const AnimationJob& job) {
  io::CheckOutputDirectory(job.output_dir, io::ExistingOutput::kMustBeEmpty, job.force, "--force");
  return std::filesystem::absolute(job.output_dir).lexically_normal();
}

// The video and contact sheet of a run, checked (extension, folder, existing
// files, fps, FFmpeg) before any work.
struct ExtraOutputs {
  std::optional<ExtraOutput> video, sheet;
  double fps = kDefaultFps;
};
ExtraOutputs CheckExtraOutputs(const AnimationJob& job, const std::filesystem::path& output_dir) {
  ExtraOutputs extras;
  extras.video = CheckExtraOutput(job.video, "--video", ".mp4", output_dir, job.force);
  extras.sheet =
      CheckExtraOutput(job.contact_sheet, "--contact-sheet", ".png", output_dir, job.force);
  if (extras.video && extras.sheet && extras.video->destination == extras.sheet->destination) {
    throw InputError("--contact-sheet " + job.contact_sheet.string() + ": same file as --video");
  }
  if (job.fps) CheckFps(*job.fps, "--fps");
  if (extras.video && !cv::videoio_registry::hasBackend(cv::CAP_FFMPEG)) {
    throw InputError("--video " + job.video.string() +
                     ": this OpenCV has no FFmpeg video backend (needed for H.264 MP4)");
  }
  return extras;
}

// The names a run writes into the output folder: every frame and report.json.
std::set<std::string> NamesInDir(const AnimationSpec& spec) {
  std::set<std::string> names = {"report.json"};
  for (int f = 0; f < spec.frame_count; ++f) names.insert(FrameFileName(spec.output_pattern, f));
  return names;
}

// The checks of the video and sheet that need the spec: no frame's name, an even
// size for H.264.
void CheckExtrasAgainstSpec(const AnimationJob& job, const ExtraOutputs& extras,
                            const std::set<std::string>& names_in_dir, const mosaic::Layout& base) {
  for (const auto& [extra, option, given] :
       {std::tuple(&extras.video, "--video", &job.video),
        std::tuple(&extras.sheet, "--contact-sheet", &job.contact_sheet)}) {
    if (*extra && (*extra)->in_output_dir &&
        names_in_dir.count((*extra)->destination.filename().string()) > 0) {
      throw InputError(std::string(option) + " " + given->string() +
                       ": the name of a frame or of report.json in the output directory");
    }
  }
  if (extras.video && (base.width % 2 != 0 || base.height % 2 != 0)) {
    throw InputError("--video " + job.video.string() +
                     ": H.264 (4:2:0) needs an even width and height; the output is " +
                     std::to_string(base.width) + "x" + std::to_string(base.height) + " (" +
                     base.where + ")");
  }
}

// One mesh per distinct combination of views: a frame showing the same views as
// an earlier one (of the frames rendered here) has the same layout, so it reuses
// that frame's mesh and image.
struct FrameMesh {
  mosaic::RayMesh mesh;
  mosaic::MeshStats stats;
  mosaic::TilingReport tiling;
  int first_frame = 0;
  double seconds = 0;
};

// Everything the frames [frames.begin, frames.end) need, built (every mesh and
// its Table 2 check, so every input error surfaces) before anything is written.
// Built in place: the light field refers to the sequence held here.
struct PreparedFrames {
  AnimationSpec spec;
  ResolvedAnimation animation;
  std::optional<ResolvedRadiance> radiance;
  render::Range frames;
  std::vector<FrameMesh> meshes;
  std::vector<int> frame_mesh;  // index into meshes, per frame of the range
  double mesh_s = 0;
  std::optional<lightfield::LightField> light_field;
  double prepare_s = 0;
};

void PrepareFrames(PreparedFrames* prepared, render::Range frames, size_t cache_bytes,
                   Clock::time_point start) {
  ResolvedAnimation& animation = prepared->animation;
  // The plane first: every frame's mesh frame and the light field share it.
  prepared->radiance.emplace(ResolveRadiance(&animation.base, animation.sequence, cache_bytes));
  prepared->frames = frames;
  prepared->frame_mesh.resize(frames.end - frames.begin);
  std::map<std::vector<int>, int> mesh_of_views;
  for (int f = frames.begin; f < frames.end; ++f) {
    const std::vector<int> views = FrameViews(animation, f);
    const auto [found, inserted] =
        mesh_of_views.emplace(views, static_cast<int>(prepared->meshes.size()));
    prepared->frame_mesh[f - frames.begin] = found->second;
    if (!inserted) continue;
    const auto mesh_start = Clock::now();
    const mosaic::Layout layout = FrameLayout(animation, f);
    mosaic::MeshBuilder builder(layout, animation.sequence);
    FrameMesh mesh;
    mesh.mesh = builder.mesh();
    mesh.stats = builder.stats();
    mesh.tiling = mosaic::CheckTiling(mesh.mesh);
    mesh.first_frame = f;
    mesh.seconds = SecondsSince(mesh_start);
    prepared->mesh_s += mesh.seconds;
    prepared->meshes.push_back(std::move(mesh));
  }
  prepared->light_field.emplace(animation.sequence, prepared->radiance->options);
  // "views": "auto": chosen on the first frame's mesh, for every frame.
  ResolveViews(animation.base, prepared->meshes.front().mesh, render::RenderOptions().use_copy_path,
               &*prepared->light_field, &*prepared->radiance);
  prepared->prepare_s = SecondsSince(start);
}

struct RenderedFrames {
  nlohmann::json list = nlohmann::json::array();  // "frames_list" entries
  int64_t violations = 0;
  double seconds = 0;
};

// Renders the prepared frames into `folder` (each PNG atomically; a frame with
// the same views as an earlier one here is a copy of its file) and returns their
// report entries.
RenderedFrames RenderFrames(const PreparedFrames& prepared, const std::filesystem::path& folder,
                            bool quiet) {
  const AnimationSpec& spec = prepared.spec;
  const ResolvedAnimation& animation = prepared.animation;
  render::RenderOptions options;
  options.supersampling = animation.base.supersampling;
  options.uncovered_transparent = animation.base.uncovered_transparent;
  options.uncovered_rgb = animation.base.uncovered_rgb;
  options.quiet = true;  // one bar for the whole animation below
  const auto start = Clock::now();
  RenderedFrames rendered;
  const bool frame_lines = FrameLinesWanted(quiet);
  std::vector<nlohmann::json> render_stats(prepared.meshes.size());
  const int count = prepared.frames.end - prepared.frames.begin;
  io::Progress progress("animate", count, quiet);
  for (int f = prepared.frames.begin; f < prepared.frames.end; ++f) {
    const auto frame_start = Clock::now();
    const int mesh_index = prepared.frame_mesh[f - prepared.frames.begin];
    const FrameMesh& mesh = prepared.meshes[mesh_index];
    const std::vector<int> frame_views = FrameViews(animation, f);
    const std::string name = FrameFileName(spec.output_pattern, f);
    const bool reused = mesh.first_frame != f;
    if (reused) {
      // The same views as an earlier frame: the same layout, so the same bytes
      // (rendering is deterministic); the earlier frame's file is copied.
      const std::filesystem::path earlier =
          folder / FrameFileName(spec.output_pattern, mesh.first_frame);
      io::WriteFileAtomic(folder / name, [&](const std::filesystem::path& temporary) {
        std::filesystem::copy_file(earlier, temporary,
                                   std::filesystem::copy_options::overwrite_existing);
      });
    } else {
      // An opaque "uncovered" colour in the layout also fills rays the light field
      // does not see (the tiler composites over it), so the frames are opaque.
      const render::RenderResult render =
          render::Render(mesh.mesh, *prepared.light_field, &*prepared.light_field, options);
      io::WriteFileAtomic(folder / name, [&](const std::filesystem::path& temporary) {
        io::WriteImage(temporary, render.rgba, io::PixelType::kUint8);
      });
      render_stats[mesh_index] = {{"copy_pixels", render.stats.copy_pixels},
                                  {"ray_pixels", render.stats.ray_pixels},
                                  {"uncovered_pixels", render.stats.uncovered_pixels}};
    }
    const double render_s = SecondsSince(frame_start);
    const double frame_mesh_s = reused ? 0.0 : mesh.seconds;
    nlohmann::json views = nlohmann::json::object();
    std::string views_text;
    for (size_t i = 0; i < spec.sweeps.size(); ++i) {
      views[spec.sweeps[i].fragment] = frame_views[i];
      views_text +=
          (i == 0 ? "" : " ") + spec.sweeps[i].fragment + "=" + std::to_string(frame_views[i]);
    }
    rendered.violations += static_cast<int64_t>(mesh.tiling.violations.size());
    nlohmann::json entry = {{"frame", f},
                            {"file", name},
                            {"views", views},
                            {"seconds", render_s + frame_mesh_s},
                            {"mesh_seconds", frame_mesh_s},
                            {"render_seconds", render_s},
                            {"mesh",
                             {{"ray_evaluations", mesh.stats.ray_evaluations},
                              {"covered_vertices", mesh.stats.covered_vertices},
                              {"blended_vertices", mesh.stats.blended_vertices},
                              {"triangles", mesh.mesh.triangles.size()}}},
                            {"render", render_stats[mesh_index]},
                            {"tiling", mosaic::TilingReportToJson(mesh.tiling, 10)}};
    if (reused) entry["reused_from"] = mesh.first_frame;
    rendered.list.push_back(std::move(entry));
    progress.Advance();
    if (frame_lines) {
      std::fprintf(
          stderr, "animate: frame %d/%d %s (%s; %s; %zu Table 2 violations) %.2f s\n", f + 1,
          spec.frame_count, name.c_str(), views_text.c_str(),
          reused
              ? ("same views as frame " + std::to_string(mesh.first_frame + 1) + ", copied").c_str()
              : "rendered",
          mesh.tiling.violations.size(), render_s + frame_mesh_s);
    }
  }
  rendered.seconds = SecondsSince(start);
  return rendered;
}

// The H.264 writer of --video, opened on its staged path before the frames are
// rendered (so that a missing encoder is an error before the work).
cv::VideoWriter OpenVideo(const AnimationJob& job, const ExtraOutput& video, double fps,
                          const mosaic::Layout& base) {
  cv::VideoWriter writer;
  const int fourcc = cv::VideoWriter::fourcc('a', 'v', 'c', '1');
  if (!writer.open(video.staged.string(), cv::CAP_FFMPEG, fourcc, fps,
                   cv::Size(base.width, base.height), true)) {
    throw InputError("--video " + job.video.string() +
                     ": FFmpeg cannot encode H.264 (fourcc avc1) here; no video written");
  }
  return writer;
}

// Feeds the frames' PNGs (their own bytes, so the video and the sheet show
// exactly them) to the open video writer and the contact sheet, and adds their
// entries to the report.
void WriteVideoAndSheet(const AnimationJob& job, const ExtraOutputs& extras,
                        const std::vector<ExtraOutput>& staged, cv::VideoWriter* writer,
                        const std::vector<std::filesystem::path>& frames, nlohmann::json* report) {
  if (!extras.video && !extras.sheet) return;
  std::vector<cv::Mat> thumbnails_source;
  for (const std::filesystem::path& frame : frames) {
    const cv::Mat rgb = OpaqueRgb(io::ReadImage(frame, io::PixelType::kUint8));
    if (extras.video) {
      cv::Mat bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      writer->write(bgr);
    }
    if (extras.sheet) thumbnails_source.push_back(rgb);
  }
  const int frame_count = static_cast<int>(frames.size());
  if (extras.video) {
    writer->release();
    std::error_code error;
    if (std::filesystem::file_size(staged.front().staged, error) == 0 || error) {
      throw std::runtime_error("--video " + job.video.string() +
                               ": the H.264 encoder wrote no data");
    }
    (*report)["video"] = {{"file", extras.video->destination.string()},
                          {"codec", "h264"},
                          {"fourcc", "avc1"},
                          {"fps", extras.fps},
                          {"frames", frame_count}};
  }
  if (extras.sheet) {
    const cv::Mat contact = ContactSheet(thumbnails_source);
    const int columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(frame_count))));
    const int rows = (frame_count + columns - 1) / columns;
    io::WriteImage(staged.back().staged, contact, io::PixelType::kUint8);
    (*report)["contact_sheet"] = {{"file", extras.sheet->destination.string()},
                                  {"columns", columns},
                                  {"rows", rows},
                                  {"thumbnail",
                                   {{"width", (contact.cols - 4 * (columns + 1)) / columns},
                                    {"height", (contact.rows - 4 * (rows + 1)) / rows}}}};
  }
}

// The report's fields that describe the animation, not one process's frames.
nlohmann::json AnimationReportHead(const AnimationJob& job, const PreparedFrames& prepared) {
  const AnimationSpec& spec = prepared.spec;
  nlohmann::json report;
  report["version"] = kAnimationVersion;
  report["spec"] = std::filesystem::absolute(job.spec).lexically_normal().string();
  report["layout"] = spec.layout.string();
  report["sequence"] = prepared.animation.base.sequence.string();
  report["frames"] = spec.frame_count;
  report["output"] = {{"width", prepared.animation.base.width},
                      {"height", prepared.animation.base.height}};
  report["mesh_update"] = "rebuild_new_views";
  report["proxy"] = RadianceReport(*prepared.radiance, prepared.light_field->Stats());
  if (!prepared.radiance->warnings.empty()) report["warnings"] = prepared.radiance->warnings;
  return report;
}

// The video and sheet staged: inside `staging` (moved in with the frames) when
// they go to the output folder, else beside their destinations through `group`.
std::vector<ExtraOutput> StageExtras(const ExtraOutputs& extras,
                                     const std::filesystem::path& staging, io::OutputGroup* group) {
  std::vector<ExtraOutput> staged;
  for (const std::optional<ExtraOutput>* extra : {&extras.video, &extras.sheet}) {
    if (!*extra) continue;
    ExtraOutput out = **extra;
    out.staged =
        out.in_output_dir ? staging / out.destination.filename() : group->Staged(out.destination);
    staged.push_back(out);
  }
  return staged;
}

// What the parts of one animation share: the hash of its inputs and the knobs.
constexpr std::string_view kPartKind = "animate";
constexpr std::string_view kPartInputs = "animation (spec, layout or sequence file)";

std::string AnimationSource(const AnimationJob& job, const PreparedFrames& prepared) {
  return render::HashFiles({job.spec, prepared.spec.layout, prepared.animation.base.sequence});
}

nlohmann::json AnimationSettings(const AnimationJob& job) {
  return {{"cache_bytes", job.cache_bytes}};
}

// A folder that parts write into: it may hold this animation's frames, its part
// records and temporaries (hidden files) of parts still running; anything else
// (and report.json: the animation there is complete) is refused unless force.
void CheckPartsFolder(const AnimationJob& job, const std::filesystem::path& dir,
                      const std::set<std::string>& names_in_dir) {
  std::error_code error;
  if (std::filesystem::exists(dir / "report.json", error)) {
    throw InputError("-o " + job.output_dir.string() +
                     ": report.json exists (the animation there is complete; nothing is "
                     "overwritten)");
  }
  if (job.force || !std::filesystem::is_directory(dir, error)) return;
  for (const std::filesystem::directory_entry& entry :
       std::filesystem::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    if (name == "parts" || name.front() == '.' || names_in_dir.count(name) > 0) continue;
    throw InputError("-o " + job.output_dir.string() + ": holds " + name +
                     ", not a frame of this animation (use --force to write into it)");
  }
}

nlohmann::json RunAnimationPart(const AnimationJob& job) {
  const render::Part part = *job.part;
  if (!job.video.empty() || !job.contact_sheet.empty()) {
    throw InputError(std::string(!job.video.empty() ? "--video" : "--contact-sheet") +
                     ": given at the merge (--merge), not to a part");
  }
  const std::filesystem::path dir = PartsOutputDir(job.output_dir);
  std::error_code error;
  if (std::filesystem::exists(dir, error) && !std::filesystem::is_directory(dir, error)) {
    throw InputError("-o " + job.output_dir.string() + ": exists and is not a directory");
  }
  const auto start = Clock::now();
  PreparedFrames prepared;
  prepared.spec = LoadAnimationSpec(job.spec);
  if (part.count > prepared.spec.frame_count) {
    throw InputError("--part " + render::ToString(part) + ": more parts than the " +
                     std::to_string(prepared.spec.frame_count) + " frames of " + job.spec.string());
  }
  prepared.animation = ResolveAnimation(prepared.spec);
  CheckPartsFolder(job, dir, NamesInDir(prepared.spec));
  const std::string source = AnimationSource(job, prepared);
  const nlohmann::json settings = AnimationSettings(job);
  for (const PartRecord& record : ReadPartRecords(dir, kPartKind)) {
    CheckSameRun(record, kPartKind, kPartInputs, source, settings, part.count);
  }
  PrepareFrames(&prepared, render::PartRange(part, prepared.spec.frame_count), job.cache_bytes,
                start);
  // Not an OwnedDirectory: the parts share the folder, and one that fails must
  // not remove the others' frames.
  io::EnsureDirectory(dir);
  const RenderedFrames rendered = RenderFrames(prepared, dir, job.quiet);
  nlohmann::json record = AnimationReportHead(job, prepared);
  record["part"] = render::ToString(part);
  record["source"] = source;
  record["settings"] = settings;
  record["frames_range"] = {prepared.frames.begin, prepared.frames.end};
  record["meshes_built"] = prepared.meshes.size();
  record["violations_total"] = rendered.violations;
  record["frames_list"] = rendered.list;
  record["timings"] = {{"prepare_s", prepared.prepare_s},
                       {"mesh_s", prepared.mesh_s},
                       {"render_s", rendered.seconds}};
  io::WriteJsonFileAtomic(PartRecordPath(dir, kPartKind, part), record);
  return record;
}

nlohmann::json MergeAnimationParts(const AnimationJob& job) {
  const std::filesystem::path dir = PartsOutputDir(job.output_dir);
  std::error_code error;
  if (!std::filesystem::is_directory(dir, error)) {
    throw InputError("-o " + job.output_dir.string() + ": no such directory (run the parts first)");
  }
  PreparedFrames prepared;
  prepared.spec = LoadAnimationSpec(job.spec);
  prepared.animation = ResolveAnimation(prepared.spec);
  const AnimationSpec& spec = prepared.spec;
  const std::set<std::string> names_in_dir = NamesInDir(spec);
  AnimationJob in_place = job;
  in_place.force = true;  // the folder holds the frames; the video and sheet keep job.force
  CheckPartsFolder(in_place, dir, names_in_dir);
  ExtraOutputs extras = CheckExtraOutputs(job, dir);
  // The video and sheet may not overwrite a frame; in the folder, a file of
  // their name that is not a frame is refused without force.
  extras.fps = job.fps ? *job.fps : spec.fps.value_or(kDefaultFps);
  CheckExtrasAgainstSpec(job, extras, names_in_dir, prepared.animation.base);
  const std::string source = AnimationSource(job, prepared);
  const nlohmann::json settings = AnimationSettings(job);
  const std::vector<PartRecord> records = ReadPartRecords(dir, kPartKind);
  for (const PartRecord& record : records) {
    CheckSameRun(record, kPartKind, kPartInputs, source, settings, records.front().part.count);
  }
  const std::map<int, const PartRecord*> by_index =
      EveryPart(records, dir, "run rayspace animate ... --part K/N first");
  nlohmann::json frames_list = nlohmann::json::array();
  int64_t violations_total = 0;
  size_t meshes_built = 0;
  int64_t plane_fallback_rays = 0, infinity_rays = 0, unseen_rays = 0;
  double prepare_s = 0, mesh_s = 0, render_s = 0;
  std::vector<std::filesystem::path> frame_files;
  for (const auto& [k, record] : by_index) {
    const render::Range range = render::PartRange(record->part, spec.frame_count);
    const nlohmann::json& list = record->json["frames_list"];
    if (!list.is_array() || static_cast<int>(list.size()) != range.end - range.begin) {
      throw InputError(record->file.string() + ": frames_list: expected " +
                       std::to_string(range.end - range.begin) + " frame entries");
    }
    for (int f = range.begin; f < range.end; ++f) {
      const std::filesystem::path file = dir / FrameFileName(spec.output_pattern, f);
      if (!std::filesystem::is_regular_file(file, error)) {
        throw InputError(file.string() +
                         ": missing (its part's record is there but the frame is not: rerun "
                         "that part)");
      }
      frame_files.push_back(file);
      frames_list.push_back(list[f - range.begin]);
    }
    violations_total += record->json.value("violations_total", int64_t{0});
    meshes_built += record->json.value("meshes_built", size_t{0});
    const nlohmann::json proxy = record->json.value("proxy", nlohmann::json::object());
    plane_fallback_rays += proxy.value("plane_fallback_rays", int64_t{0});
    infinity_rays += proxy.value("infinity_rays", int64_t{0});
    unseen_rays += proxy.value("unseen_rays", int64_t{0});
    const nlohmann::json timings = record->json.value("timings", nlohmann::json::object());
    prepare_s += timings.value("prepare_s", 0.0);
    mesh_s += timings.value("mesh_s", 0.0);
    render_s += timings.value("render_s", 0.0);
  }
  nlohmann::json report = records.front().json;
  for (const char* key : {"part", "source", "settings", "frames_range", "frames_list"}) {
    report.erase(key);
  }
  report["spec"] = std::filesystem::absolute(job.spec).lexically_normal().string();
  report["parts"] = by_index.size();
  report["meshes_built"] = meshes_built;
  report["violations_total"] = violations_total;
  report["proxy"]["plane_fallback_rays"] = plane_fallback_rays;
  report["proxy"]["infinity_rays"] = infinity_rays;
  report["proxy"]["unseen_rays"] = unseen_rays;

  // Video and sheet staged as a whole run stages them (inside the folder: beside
  // the frames under a temporary name), then everything appears together.
  const std::filesystem::path staging = dir / (".merge-" + std::to_string(::getpid()));
  const io::InterruptCleanup staging_cleanup(staging, io::InterruptCleanup::Kind::kTree);
  io::OutputGroup group;
  const std::vector<ExtraOutput> staged = StageExtras(extras, staging, &group);
  try {
    io::EnsureDirectory(staging);
    cv::VideoWriter writer;
    if (extras.video) writer = OpenVideo(job, staged.front(), extras.fps, prepared.animation.base);
    WriteVideoAndSheet(job, extras, staged, &writer, frame_files, &report);
    report["frames_list"] = frames_list;
    report["timings"] = {{"prepare_s", prepare_s},
                         {"mesh_s", mesh_s},
                         {"render_s", render_s},
                         {"seconds_per_frame", render_s / spec.frame_count}};
    for (const ExtraOutput& extra : staged) {
      if (extra.in_output_dir) std::filesystem::rename(extra.staged, extra.destination);
    }
    group.Commit();
    io::WriteJsonFileAtomic(dir / "report.json", report);  // last: it marks DIR complete
  } catch (...) {
    std::filesystem::remove_all(staging, error);
    throw;
  }
  std::filesystem::remove_all(staging, error);
  std::filesystem::remove_all(dir / "parts", error);
  return report;
}

}  // namespace

nlohmann::json RunAnimation(const AnimationJob& job) {
  if (job.part && job.merge) throw InputError("--part: not with --merge");
  if (job.part) return RunAnimationPart(job);
  if (job.merge) return MergeAnimationParts(job);
  // --- Output folder policy first.
  const std::filesystem::path output_dir = CheckOutputDir(job);
  ExtraOutputs extras = CheckExtraOutputs(job, output_dir);

  // --- Every frame's mesh and tiling check before anything is written.
  const auto start = Clock::now();
  PreparedFrames prepared;
  prepared.spec = LoadAnimationSpec(job.spec);
  prepared.animation = ResolveAnimation(prepared.spec);
  const AnimationSpec& spec = prepared.spec;
  extras.fps = job.fps ? *job.fps : spec.fps.value_or(kDefaultFps);
  const std::set<std::string> names_in_dir = NamesInDir(spec);
  CheckExtrasAgainstSpec(job, extras, names_in_dir, prepared.animation.base);
  PrepareFrames(&prepared, render::Range{0, spec.frame_count}, job.cache_bytes, start);

  // --- Render into a staging folder next to the destination.
  const std::filesystem::path staging =
      output_dir.parent_path() /
      ("." + output_dir.filename().string() + ".partial-" + std::to_string(::getpid()));
  // Removed by the signal handler if the run is interrupted.
  const io::InterruptCleanup staging_cleanup(staging, io::InterruptCleanup::Kind::kTree);
  std::filesystem::remove_all(staging);
  io::EnsureDirectory(staging);
  // Outputs outside the output folder: staged beside their destinations, renamed
  // over them after the folder is in place (removed if anything fails before).
  io::OutputGroup group;
  const std::vector<ExtraOutput> staged = StageExtras(extras, staging, &group);
  nlohmann::json report;
  try {
    cv::VideoWriter writer;
    if (extras.video) writer = OpenVideo(job, staged.front(), extras.fps, prepared.animation.base);
    const RenderedFrames rendered = RenderFrames(prepared, staging, job.quiet);
    report = AnimationReportHead(job, prepared);
    report["meshes_built"] = prepared.meshes.size();
    report["violations_total"] = rendered.violations;
    std::vector<std::filesystem::path> frame_files;
    for (int f = 0; f < spec.frame_count; ++f) {
      frame_files.push_back(staging / FrameFileName(spec.output_pattern, f));
    }
    WriteVideoAndSheet(job, extras, staged, &writer, frame_files, &report);
    report["frames_list"] = rendered.list;
    report["timings"] = {{"prepare_s", prepared.prepare_s},
                         {"mesh_s", prepared.mesh_s},
                         {"render_s", rendered.seconds},
                         {"seconds_per_frame", rendered.seconds / spec.frame_count}};
    io::WriteJsonFileAtomic(staging / "report.json", report);

    // --- Move into place (same filesystem: renames). Without --force the
    // output folder (new or empty when checked) is replaced by the staging
    // folder in one rename, which fails if another run filled the folder
    // meanwhile: of two runs into one new folder, one refuses. With --force
    // into a folder that holds files, the frames are renamed in one by one.
    // The outputs outside the folder follow (OutputGroup::Commit).
    std::error_code error;
    const bool replace_whole = !job.force || !std::filesystem::exists(output_dir, error) ||
                               std::filesystem::is_empty(output_dir, error);
    if (replace_whole) {
      std::filesystem::rename(staging, output_dir, error);
      if (error) {
        throw InputError("-o " + job.output_dir.string() +
                         ": another run wrote into this directory meanwhile (" + error.message() +
                         ")");
      }
    } else {
      io::EnsureDirectory(output_dir);
      std::vector<std::string> names(names_in_dir.begin(), names_in_dir.end());
      for (const ExtraOutput& extra : staged) {
        if (extra.in_output_dir) names.push_back(extra.destination.filename().string());
      }
      for (const std::string& name : names) {
        std::filesystem::rename(staging / name, output_dir / name);
      }
      std::filesystem::remove_all(staging);
    }
    group.Commit();
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove_all(staging, ignored);
    throw;
  }
  return report;
}

}  // namespace rayspace::apps

// Faux animation from a turntable sequence (paper sec. 6.2-6.3, Figure 12): a base
// layout whose fragments are source views (e.g. head, body and tail of the
// figure, overlapping so that Algorithm 1 blends the seams), and a list of
// fragments whose source view sweeps over a range of turntable views while the
// others keep theirs (Figure 12 turns the head and the hind quarters, each with
// its own sweep). Every frame is an ordinary layout: its ray mesh is built by
// MeshBuilder, checked against Table 2 (CheckTiling) and rendered by the tiler
// from the LightField (copy path for the unblended source-view regions).
// Mesh updates: MeshBuilder's one incremental update, SetPlacement, moves a
// fragment but cannot change its source view, and a new view changes every ray
// of the fragment; so a frame whose views no earlier frame had gets a new
// MeshBuilder, and a frame with the same views as an earlier one (a ping-pong
// sweep passes every view twice) is the same layout: it reuses that frame's
// mesh and image (MeshStats::ray_evaluations says how many vertex rays a build
// took).
//
// Spec file (JSON, version 1). Paths are relative to the spec file.
//
//   {
//     "version": 1,
//     "layout": "figure_parts.json",         // base layout (mosaic/layout.h)
//     "frames": 24,                          // >= 1
//     "output": "frame_%04d.png",            // optional; one %d / %0Nd, a file name
//     "fps": 12,                             // optional video frame rate, > 0, <= 1000
//                                            // (--fps overrides; default kDefaultFps)
//     "animate": [                           // >= 1 entries, distinct fragments, each
//                                            // with its own sweep and motion
//       {"fragment": "head",                 // a fragment name of the base layout;
//                                            // its source must be a view
//        "views": [3, 9],                    // first and last view INDEX (0-based,
//                                            // into the sequence's views)
//        "motion": "ping_pong",              // optional: "ping_pong" (default) or "once"
//        "phase": 0.25,                      // optional, [0, 1): ping_pong only, the
//                                            // fraction of the loop it starts at
//        "anchor": [0.31, 0, 0.22]}          // optional world point kept in place
//     ]
//   }
// A spec with one entry in "animate" (the only form of earlier files) reads as before.
//
// View of an animated fragment at frame f of N (views [a, b]):
//   once:      t = f / (N - 1)                       (t = 0 for N = 1)
//   ping_pong: t = 1 - |1 - 2 x|, x = frac(f / N + phase)
//              (a seamless loop: a -> b -> back towards a)
//   view = a + round(t (b - a))  (halves away from zero, robust to rounding noise).
// A frame whose views equal an earlier frame's is that frame's layout: its mesh
// is reused and its PNG is a copy of the earlier one (rendering is deterministic).
// Anchor: with p_0 and p_v the anchor's pixels in the base view and in view v
// (calib::ProjectToPixel), the frame's fragment is view v with placement
// A' = A * translate(p_0 - p_v) and crop translated by p_v - p_0, so the anchor
// lands on the same output pixel and the crop covers the same output region as
// in the base layout (the head stays attached to the body while it turns).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "calib/sequence.h"
#include "mosaic/layout.h"
#include "render/parts.h"

namespace rayspace::apps {

inline constexpr int kAnimationVersion = 1;
inline constexpr double kDefaultFps = 12;  // video frame rate without "fps" or --fps

enum class SweepMotion { kPingPong, kOnce };

struct FragmentSweep {
  std::string fragment;  // fragment name in the base layout
  int from_view = 0;     // view indices into the sequence
  int to_view = 0;
  SweepMotion motion = SweepMotion::kPingPong;
  double phase = 0;                       // [0, 1), ping_pong only
  std::optional<Eigen::Vector3d> anchor;  // world
};

struct AnimationSpec {
  std::filesystem::path layout;  // absolute after LoadAnimationSpec
  int frame_count = 0;
  std::string output_pattern = "frame_%04d.png";
  std::vector<FragmentSweep> sweeps;
  std::optional<double> fps;        // "fps", validated (finite, in (0, 1000])
  std::string where = "animation";  // names the spec in errors
};

// Reads and validates the spec's own fields: InputError "FILE: field: what" for a
// missing or unsupported version, frames < 1, a bad output pattern, an empty
// "animate", a repeated fragment, an unknown motion, a phase outside [0, 1) or
// with "once", a non-finite anchor, an fps that is not a number in (0, 1000].
// Fragment names and view indices are checked against the base layout and its
// sequence by ResolveAnimation.
AnimationSpec LoadAnimationSpec(const std::filesystem::path& file);
AnimationSpec AnimationSpecFromJson(const nlohmann::json& json,
                                    const std::filesystem::path& base_dir, std::string_view where);

// The file name of frame `frame` (the pattern's %d / %0Nd replaced).
std::string FrameFileName(const std::string& pattern, int frame);

// The view index of a sweep at frame f of N (formula in the file comment).
int SweepView(const FragmentSweep& sweep, int frame, int frame_count);

// The base layout and sequence with every sweep resolved to a fragment index.
// Throws InputError naming the spec and field for an unknown fragment name, a
// fragment whose source is not a view, a view index outside the sequence, or
// an anchor that does not project into the base view or a swept view.
struct ResolvedAnimation {
  AnimationSpec spec;
  mosaic::Layout base;
  calib::Sequence sequence;
  std::vector<int> fragment_index;  // per sweep, into base.fragments
};
ResolvedAnimation ResolveAnimation(const AnimationSpec& spec);

// The layout of frame `frame`: the base layout with each swept fragment's view
// (and, with an anchor, placement and crop) replaced. Its `where` names the spec
// and the frame, so mesh-building errors name them.
mosaic::Layout FrameLayout(const ResolvedAnimation& animation, int frame);
// The view index of every sweep at `frame` (same order as spec.sweeps).
std::vector<int> FrameViews(const ResolvedAnimation& animation, int frame);

struct AnimationJob {
  std::filesystem::path spec;
  std::filesystem::path output_dir;
  bool force = false;  // allow a non-empty output_dir, overwrite video/contact_sheet
  // Optional outputs, written with the frames (all or nothing). Each may be inside
  // output_dir (then it moves in with the frames) or in an existing folder.
  std::filesystem::path video;             // ".mp4": H.264, one video frame per PNG
  std::optional<double> fps;               // video frame rate; overrides the spec's
  std::filesystem::path contact_sheet;     // ".png": every frame as a thumbnail, a grid
  size_t cache_bytes = size_t{512} << 20;  // light field image budget
  bool quiet = false;
  // Several machines (docs/cluster.md): render only part K of N of the frames
  // into output_dir, which the parts share, or (merge) assemble the parts' frames
  // there into the run's report.json, video and contact sheet.
  std::optional<render::Part> part;
  bool merge = false;
};

// Loads and resolves the spec, builds and checks every frame's mesh (all input
// errors surface here, before anything is written), then renders the frames into
// a staging folder next to output_dir and moves them, with report.json, into
// output_dir at the end (nothing is left behind on failure). With an opaque
// "uncovered" colour in the base layout, each frame is composited over it
// (pixels the light field does not see, alpha < 1, get the colour), so frames
// are opaque; with the default transparent policy they keep their alpha. Throws InputError
// if output_dir exists and is not an empty directory (unless force). Returns the
// report (also written to output_dir/report.json):
//   {"version", "spec", "layout", "sequence", "frames", "output": {width, height},
//    "mesh_update": "rebuild_new_views", "meshes_built", "violations_total",
//    "video": {"file", "codec": "h264", "fourcc": "avc1", "fps", "frames"} (with video),
//    "contact_sheet": {"file", "columns", "rows", "thumbnail": {width, height}},
//    "frames_list": [{"frame", "file", "views": {name: index}, "seconds",
//                     "mesh_seconds" (0 for a reused mesh), "reused_from" (the
//                     earlier frame with the same views whose mesh and PNG it
//                     reuses, or absent; "render" is then that frame's),
//                     "mesh": {"ray_evaluations", "covered_vertices",
//                              "blended_vertices", "triangles"},
//                     "render": {"copy_pixels", "ray_pixels", "uncovered_pixels"},
//                     "tiling": TilingReportToJson(..., 10)}],
//    "timings": {"prepare_s", "mesh_s", "render_s", "seconds_per_frame"}}
//
// Video (job.video): H.264 (fourcc avc1) in MP4 through OpenCV's FFmpeg backend,
// one video frame per PNG frame at job.fps, else the spec's "fps", else
// kDefaultFps. A frame with transparent pixels is composited over black (the
// contact sheet too). InputError, before anything is written, for an extension
// other than .mp4, a folder that does not exist or is not writable, an existing
// file without force, an fps that is not a number in (0, 1000], an odd output
// width or height (H.264 4:2:0), an OpenCV without the FFmpeg backend or an FFmpeg
// without an H.264 encoder (no other codec is ever written instead).
//
// Progress: with stderr a terminal, a bar (io/progress.h); otherwise one line per
// frame ("animate: frame 3/24 ..."); neither when quiet.
//
// Parts (job.part = K/N): the frames [floor((K-1) F / N), floor(K F / N)) of the
// F frames, rendered into output_dir (created if missing; all parts share it),
// each PNG atomically, then the part's record output_dir/parts/animate-K-of-N.json
// (the part, the SHA-1 of the spec, layout and sequence files, its frames'
// report entries). A frame with the same views as an earlier frame of the same
// part is a copy of it; one whose earlier twin is in another part is rendered
// (the same bytes). The folder may hold this animation's frames, its records and
// hidden temporaries of parts still running; anything else, or a report.json (a
// merged run), is an InputError (anything else: unless force). --video and
// --contact-sheet are given to the merge. A rerun of a part replaces its frames.
// Merge (job.merge): checks every record (all N parts, of these files and
// settings, every frame there), writes the video and contact sheet from the
// frames, report.json last (its "frames_list" is the parts' entries in frame
// order; counts and timings are the parts' sums; "parts": N), and removes
// output_dir/parts. The frames have the bytes of a single run's.
nlohmann::json RunAnimation(const AnimationJob& job);

// The contact sheet of `frames` (8-bit RGB, all one size): columns =
// ceil(sqrt(N)), rows = ceil(N / columns), thumbnails scaled by
// min(1, 1600 / (columns * width)) (at least 1 px), row-major in frame order,
// 4 px white gaps and border.
cv::Mat ContactSheet(const std::vector<cv::Mat>& frames);

}  // namespace rayspace::apps

// Layout: what a multiperspective image is made of — an output size, a mesh cell
// size, the radiance source it draws on (a calibrated sequence, or a 3D model that
// is ray traced: paper sec. 5.1), an optional explicit two-plane
// frame, radiance-lookup options, the uncovered-pixel policy, and a list of
// fragments (GLC images cropped by a polygon and placed by an affine map).
// Paper sec. 4.2 ("image layout").
//
// File format: mosaic/io/layout_json.h reads and writes it (JSON, version 1;
// docs/layout.md has the full reference, examples/layouts/ has examples). Paths
// are relative to the layout file.
//
//   {
//     "version": 1,
//     "sequence": "../seq/views.json",            // or a 3D model in "radiance"
//     "output": {"width": 1600, "height": 600},
//     "mesh": {"cell_px": 16},                      // optional, default 16; or
//     "mesh": {"cell_px": "auto", "min_px": 4, "max_px": 64, "tolerance_px": 0.1},
//     "frame": {"origin": [x,y,z], "normal": [x,y,z], "spacing": 80},  // optional
//     "frames": [{"x": [x0, x1], "origin": ..., "normal": ..., "spacing": ...}, ...],
//                                                   // optional, not with "frame"
//     "radiance": {"proxy": "auto"|"depth_maps"|"plane", "views": 2,
//                  "interpolation": "bilinear"|"bicubic"|"lanczos3",  // optional
//                  "minification": "mip"|"none",  // optional, default mip
//                  "consensus_views": 6,          // optional, 0-16 (estimated depth)
//                  "plane": {"point": [x,y,z], "normal": [x,y,z]} | "auto"},  // or "plane_z": z
//     // without "sequence": "radiance": {"model": "scene.obj"} | {"builtin": "teapot",
//     //                                                          "seed": 1}
//     "uncovered": "transparent" | [r, g, b],       // optional, default transparent
//     "supersampling": 1,                            // optional, per axis
//     "sampling_planes": false,                      // optional (paper sec. 5)
//     "fragments": [
//       {"name": "key0",                             // optional, default "fragment<i>"
//        "source": {"view": "0003"},                 // a source view (pinhole GLC)
//        "crop": [[x, y], ...],                      // optional polygon, fragment pixels
//        "placement": {"translate": [tx, ty], "rotate_deg": 0,
//                      "scale": 1 | [sx, sy]}        // or {"matrix": [[a,b,tx],[c,d,ty]]}
//       },
//       {"source": {"pushbroom": {"from_view": "0000", "to_view": "0040",
//                                 "size": [800, 480], "focal_px": 500}}, ...},
//       {"source": {"xslit": {"from_view": "0000", "to_view": "0040",
//                             "size": [800, 480], "focal_px": 500,
//                             "second_slit_distance": 300}}, ...},
//       {"source": {"glc": {"size": [w, h], "generators": [
//           {"pixel": [x, y], "origin": [x,y,z], "direction": [x,y,z]}, x3]}}},
//       {"source": {"camera": {"width": w, "height": h,       // a virtual pinhole camera
//           "intrinsics": {"fx": .., "fy": .., "cx": .., "cy": ..},
//           "world_from_cam": [[..], [..], [..], [0, 0, 0, 1]]}}}]  // or "look_at":
//           // {"center": [x,y,z], "target": [x,y,z], "up": [x,y,z]}
//   }
//
// A layout with a model has no sequence: its fragments are glc or camera ones
// (view, pushbroom and xslit fragments are views of a sequence).
//
// Placement: output_pixel = translate + R(rotate_deg) * diag(scale) * fragment_pixel
// (scale first, then rotation, then translation), or an explicit 2x3 matrix. Any
// invertible affine map is allowed (affine relations are kept, sec. 4.2).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/camera.h"
#include "glc/plane.h"
#include "scene/interpolation.h"

namespace rayspace::mosaic {

inline constexpr int kLayoutVersion = 1;

enum class FragmentKind {
  kView,       // a source view: pinhole GLC, rays = calib::PixelToRay of its pixels
  kPushbroom,  // synthesised from a flight segment (see fragment.h)
  kXslit,      // synthesised from a flight segment and a second slit (see fragment.h)
  kGlc,        // three explicit generator rays at three fragment pixels
  kCamera,     // a virtual pinhole camera (intrinsics + pose), no source images
};
// "view", "pushbroom", "xslit", "glc", "camera"
std::string_view ToString(FragmentKind kind);
// kView and kCamera: a pinhole camera whose rays are calib::PixelToRay.
inline bool IsCameraKind(FragmentKind kind) {
  return kind == FragmentKind::kView || kind == FragmentKind::kCamera;
}
// kView, kPushbroom, kXslit: defined by views of a sequence.
inline bool NeedsSequence(FragmentKind kind) {
  return kind == FragmentKind::kView || kind == FragmentKind::kPushbroom ||
         kind == FragmentKind::kXslit;
}

struct GlcGenerator {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();       // fragment pixels
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();      // world
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // world, not necessarily unit
};

struct FragmentSpec {
  std::string name;
  FragmentKind kind = FragmentKind::kView;
  std::string view;                 // kView: view id
  std::string from_view, to_view;   // kPushbroom, kXslit: flight segment between view centres
  double focal_px = 0;              // kPushbroom, kXslit: across-track focal; 0 = from_view's fy
  double second_slit_distance = 0;  // kXslit: metres along from_view's optical axis (!= 0)
  int width = 0, height = 0;        // kPushbroom, kXslit, kGlc: fragment size (kView: the camera's)
  std::array<GlcGenerator, 3> generators;  // kGlc
  calib::Camera camera;                    // kCamera (its width and height are the fragment's)
  std::vector<Eigen::Vector2d> crop;       // polygon in fragment pixels; empty = whole fragment
  Eigen::Affine2d output_from_fragment = Eigen::Affine2d::Identity();
};

struct FrameSpec {                                     // an explicit mosaic TwoPlaneFrame
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();    // world, on the uv plane
  Eigen::Vector3d normal = -Eigen::Vector3d::UnitZ();  // frame z: from uv plane towards st plane
  double spacing = 1;                                  // world distance between the planes (> 0)
};

// One frame of a mosaic over several frames (mosaic/ray_mesh.h "Several frames"):
// the mesh cells whose centre lies in [x_begin, x_end) of the output (the last
// interval closed) are interpolated in `frame`. The intervals of a layout's
// `frames` are given in order and tile [-0.5, width - 0.5] exactly.
struct ColumnFrameSpec {
  double x_begin = 0, x_end = 0;  // output pixels
  FrameSpec frame;
};

enum class ProxyChoice { kAuto, kDepthMaps, kPlane };  // kAuto: depth maps if every view has one
std::string_view ToString(ProxyChoice proxy);          // "auto", "depth_maps", "plane"

struct RadianceSpec {
  ProxyChoice proxy = ProxyChoice::kAuto;
  // The proxy plane (and the light field's candidate search), any orientation;
  // "plane_z": z is the plane {(0, 0, z), (0, 0, 1)}. None = "auto": the
  // sequence's dominant surface (calib/dominant_plane.h), resolved when rendering.
  std::optional<glc::Plane> plane;
  int views = 2;  // k: views blended per ray
  // "views": "auto": k chosen when rendering, from the rays the light field
  // answers (apps/views_choice.h); `views` is then unused.
  bool views_auto = false;
  // How source images are read between their pixels ("interpolation").
  scene::Interpolation interpolation = scene::Interpolation::kBilinear;
  // How they are read where an output sample spans more than one of their pixels
  // ("minification").
  scene::Minification minification = scene::Minification::kMip;
  // Estimated depth maps: the views whose hits vote on a ray's surface
  // ("consensus_views", lightfield::LightFieldOptions::consensus_views, whose
  // default this is); 0: the nearest hit, as for exact maps.
  int consensus_views = 6;
  static constexpr int kMaxConsensusViews = 16;  // as LightFieldOptions allows
  // A 3D model that is ray traced instead of a sequence's light field.
  struct Model {
    std::filesystem::path obj;  // a Wavefront OBJ (+ MTL), absolute after LoadLayout; or
    std::string builtin;        // a built-in scene (scene::BuiltinSceneNames())
    uint64_t seed = 1;          // the built-in scene's seed
    // The layout field that names it, for messages: "radiance.model" or
    // "radiance.builtin".
    std::string Field() const { return obj.empty() ? "radiance.builtin" : "radiance.model"; }
  };
  std::optional<Model> model;  // set: Layout::sequence is empty
};

// "cell_px": "auto": cells adapted to where the rays curve (mosaic/adaptive_cells.h),
// between min_px and max_px, the ray field's deviation from the cells' linear
// interpolation at most tolerance_px output pixels.
struct AdaptiveCellSpec {
  int min_px = 4;
  int max_px = 64;
  double tolerance_px = 0.1;
  bool operator==(const AdaptiveCellSpec&) const = default;
};

struct Layout {
  std::filesystem::path sequence;  // absolute after LoadLayout; empty with radiance.model
  int width = 0, height = 0;       // output pixels
  int cell_px = 16;                // mesh cell size in pixels (speed/accuracy knob)
  std::optional<AdaptiveCellSpec> adaptive_cells;  // set: "cell_px": "auto" (cell_px unused)
  std::optional<FrameSpec> frame;  // none: chosen from the rays (see mosaic_frame.h)
  std::vector<ColumnFrameSpec>
      frames;  // non-empty: several frames by output column (not with frame)
  RadianceSpec radiance;
  bool uncovered_transparent = true;  // else opaque uncovered_rgb
  Eigen::Vector3f uncovered_rgb = Eigen::Vector3f::Zero();
  int supersampling = 1;  // per axis, 1..16
  // Fit sampling planes to the scene depth and render with them where they reduce
  // the within-triangle distortion (mosaic/sampling_plane.h); `render
  // --sampling-planes` turns them on too. A sequence's depth only: not with a model.
  bool sampling_planes = false;
  std::vector<FragmentSpec> fragments;
  // Names the layout in errors ("layouts/demo.json"); set by LoadLayout.
  std::string where = "layout";
};

// output_pixel = translate + R(rotate_deg) * diag(scale) * fragment_pixel.
Eigen::Affine2d MakePlacement(const Eigen::Vector2d& translate, double rotate_deg = 0,
                              const Eigen::Vector2d& scale = Eigen::Vector2d::Ones());

// Validation of an in-memory layout (the checks of LoadLayout that do not need
// the JSON). Throws InputError naming layout.where and the field.
void ValidateLayout(const Layout& layout);

}  // namespace rayspace::mosaic

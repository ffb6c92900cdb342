// Scene: triangle meshes ray traced with Embree 3, with procedural or image
// textures and simple deterministic shading. A Scene is a RadianceSource: any
// array of world rays -> colour, coverage and hit distance (point samples; callers
// supersample, see render_view.h).
//
// Shading (deterministic, view-independent = Lambertian, so that image-based
// rendering from source views can reproduce it exactly):
//   rgb = albedo(uv) * (ambient + (1 - ambient) * max(0, n . sun))
// with n the geometric normal turned towards the ray (two-sided surfaces), sun a
// fixed unit direction towards the light, no shadows. A material marked unlit
// returns albedo(uv) unchanged (used for texture-exact tests).
// Miss (background): rgb = sky colour, alpha 0, depth 0.
//
// Built-in scenes (MakeBuiltinScene), world frame right-handed, metres, z up:
//
//  "city": ground plane z=0 over [-100,100] x [-100,100] m (ground extends to
//          [-400,400]^2 so oblique views do not see its edge), roads 10 m wide on
//          a 40 m grid (x, y = -80, -40, 0, 40, 80) with lane markings and
//          zebra crossings, 3 m sidewalks, per-block buildings 5 m to at most 60 m tall
//          (seeded) with window-grid facades and textured roofs.
//          Recommended flight (= calib::FlightPathOptions defaults): altitude
//          80 m (60..120 m works), straight line along +x over y = 0 from
//          x = -100 to x = 100, camera looking down (nadir) or tilted up to ~45
//          degrees, horizontal FOV ~60 degrees. From 80 m
//          a 50 m roof is 2.7x closer than the ground: strong parallax/occlusion.
//  "teapot": the Utah teapot (Newell's 32 bicubic Bezier patches, 306 control
//          points) tessellated (14x14 per patch), scaled by 0.2 (1.3 m from spout to
//          handle, 0.63 m tall), standing on a textured disc stand of radius 0.8 m
//          (top at z = -0.25, bottom at z = -0.3); centred at the origin, z up.
//  "figure": a four-legged creature with a distinct head (sphere with eyes and
//          snout), body (ellipsoid) and tail (tapered curled tube), facing +x, on
//          the same stand; x in about [-0.65, 0.55], z up to about 0.5.
//  "turntable": teapot and figure side by side on one stand of radius 1.3 m.
//  Recommended turntable: centre (0,0,0), axis +z, radius 3.5 m (5 m for
//  "turntable"), elevation ~20 degrees, horizontal FOV ~40 degrees (the CLI
//  defaults).
//
// Textures on the built-ins are procedural with detail that exposes resampling
// errors: sharp edges, fine stripes, checkers, text-like glyph rows, window grids.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "glc/ray.h"
#include "scene/radiance.h"

namespace rayspace::scene {

// Albedo patterns, evaluated on the surface's uv coordinates (metres for the
// built-in scenes: `period` is in uv units).
enum class Pattern {
  kSolid,       // base
  kChecker,     // base / accent squares of side period/2
  kStripes,     // stripes along u, accent width = period * duty
  kGlyphs,      // rows of text-like 5x7 glyphs (accent ink on base paper), cell = period
  kWindows,     // facade: window grid, windows accent with frames, floors every period
  kGrid,        // thin accent lines (width period * duty) on base, both directions
  kImage,       // image texture (bilinear, repeat), uv in [0,1], v up (OBJ convention)
  kCityGround,  // uv = world xy (m): 10 m roads every `period` m within |x|,|y| <= 100,
                // lane paint, zebra crossings, tiled sidewalks, grass (base) elsewhere
};

struct Material {
  Pattern pattern = Pattern::kSolid;
  Eigen::Vector3f base_rgb{0.7f, 0.7f, 0.7f};
  Eigen::Vector3f accent_rgb{0.1f, 0.1f, 0.1f};
  double period = 1.0;  // uv units per pattern repeat (> 0)
  double duty = 0.5;    // fraction of the period in accent (stripes, grid, windows)
  uint64_t seed = 0;    // varies glyph shapes / lit windows, deterministic
  // kImage: CV_32FC3 RGB in [0,1], shared between materials.
  std::shared_ptr<const cv::Mat> image;
  bool lit = true;  // false: rgb = albedo exactly (no shading)
};

// Albedo of `material` at texture coordinate `uv`, rgb in [0,1].
Eigen::Vector3f EvaluateAlbedo(const Material& material, const Eigen::Vector2d& uv);

// A triangle mesh in world coordinates. uvs: one per position, or empty (then
// uv = (0,0) everywhere — fine for kSolid). material: index into
// SceneDescription::materials.
struct Mesh {
  std::string name;
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3i> triangles;  // indices into positions
  std::vector<Eigen::Vector2f> uvs;        // per position (same size) or empty
  int material = 0;
};

struct SceneDescription {
  std::string name;
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  Eigen::Vector3d sun_direction = Eigen::Vector3d(0.35, 0.25, 0.9).normalized();  // towards the sun
  float ambient = 0.45f;
  Eigen::Vector3f sky_rgb{0.62f, 0.75f, 0.92f};
};

// A ray/scene intersection (closest hit with t > 0).
struct Hit {
  double t = 0;              // hit = origin + t * direction
  Eigen::Vector3d position;  // world
  Eigen::Vector3d normal;    // unit geometric normal, facing the ray
  Eigen::Vector2d uv;        // interpolated texture coordinate
  int mesh = -1;             // index into SceneDescription::meshes
  int triangle = -1;
};

class Scene : public RadianceSource {
 public:
  // Validates the description (indices in range, finite positions, material
  // indices valid, periods > 0, image materials have images): RAYSPACE_CHECK on
  // programming errors. Builds the Embree BVH (high quality, static).
  explicit Scene(SceneDescription description);
  ~Scene() override;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // Point sample per ray (see the file comment for shading). Uses Embree's
  // stream query (rtcIntersect1M) over the batch with the coherent flag.
  // Deterministic per ray. Directions need not be unit; zero directions miss.
  void Sample(std::span<const glc::Ray> rays, std::span<RaySample> out) const override;

  // Closest hit, for tests and tools. none on a miss.
  std::optional<Hit> Intersect(const glc::Ray& ray) const;

  // Axis-aligned bounds of all geometry (world, metres).
  Eigen::AlignedBox3d Bounds() const;
  const SceneDescription& description() const;
  size_t TriangleCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Loads a Wavefront OBJ (+ MTL): triangulated polygons, per-face-vertex uvs,
// materials with Kd (colour) and map_Kd (image texture read with OpenImageIO,
// path relative to the MTL file). Faces without a material are light grey.
// Throws InputError naming the file (and the line or field) if the OBJ is missing
// or malformed (bad index, non-finite coordinate, no faces), or a texture is
// missing or unreadable.
std::unique_ptr<Scene> LoadObjScene(const std::filesystem::path& obj_file);

// "city", "teapot", "figure", "turntable" (see the file comment for extents).
// Same name and seed give the same scene. Throws InputError for an unknown name.
std::unique_ptr<Scene> MakeBuiltinScene(std::string_view name, uint64_t seed);
std::vector<std::string> BuiltinSceneNames();

// The built-in scene's description (to combine with other meshes or inspect).
SceneDescription MakeBuiltinDescription(std::string_view name, uint64_t seed);

}  // namespace rayspace::scene

// Built-in procedural scenes: "city", "teapot", "figure", "turntable" (scene.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "base/error.h"
#include "scene/mesh_builder.h"
#include "scene/scene.h"
#include "scene/teapot_data.h"

namespace rayspace::scene {
namespace {

using internal::SceneRng;
constexpr double kPi = std::numbers::pi;

int AddMaterial(SceneDescription& d, Material m) {
  d.materials.push_back(std::move(m));
  return static_cast<int>(d.materials.size()) - 1;
}

Mesh& NewMesh(SceneDescription& d, std::string name, int material) {
  Mesh mesh;
  mesh.name = std::move(name);
  mesh.material = material;
  d.meshes.push_back(std::move(mesh));
  return d.meshes.back();
}

Material Make(Pattern pattern, Eigen::Vector3f base, Eigen::Vector3f accent, double period,
              double duty = 0.5, uint64_t seed = 0) {
  Material m;
  m.pattern = pattern;
  m.base_rgb = base;
  m.accent_rgb = accent;
  m.period = period;
  m.duty = duty;
  m.seed = seed;
  return m;
}

// --- city ----------------------------------------------------------------------

constexpr double kCityHalfExtent = 100;    // buildings and roads within |x|, |y| <= 100
constexpr double kGroundHalfExtent = 400;  // ground plane beyond, so views never see its edge
constexpr double kBlockPitch = 40;         // road centrelines at -80, -40, 0, 40, 80
constexpr double kStreetHalfWidth = 8;     // 5 m half road + 3 m sidewalk

// Buildable intervals along one axis: the cells between road centrelines and the
// city edge, minus the street half-widths on sides that border a road.
std::vector<std::pair<double, double>> BuildableIntervals() {
  const std::array<double, 7> edges = {-100, -80, -40, 0, 40, 80, 100};
  std::vector<std::pair<double, double>> out;
  for (size_t i = 0; i + 1 < edges.size(); ++i) {
    const double lo = edges[i] + (i == 0 ? 0 : kStreetHalfWidth);
    const double hi = edges[i + 1] - (i + 2 == edges.size() ? 0 : kStreetHalfWidth);
    out.emplace_back(lo, hi);
  }
  return out;
}

SceneDescription MakeCity(uint64_t seed) {
  SceneDescription d;
  d.name = "city";
  SceneRng rng(seed * 0x51ed27aa3c5f1d2bULL + 17);

  const int ground =
      AddMaterial(d, Make(Pattern::kCityGround, {0.42f, 0.55f, 0.3f}, {0, 0, 0}, kBlockPitch));
  Mesh& ground_mesh = NewMesh(d, "ground", ground);
  const double g = kGroundHalfExtent;
  internal::AddQuad(ground_mesh, {-g, -g, 0}, {g, -g, 0}, {g, g, 0}, {-g, g, 0}, {-g, -g}, {g, -g},
                    {g, g}, {-g, g});

  // Facade and roof palettes. Window period = floor height (m); duty = window width fraction.
  const std::array<std::pair<Eigen::Vector3f, Eigen::Vector3f>, 6> facades = {{
      {{0.62f, 0.32f, 0.25f}, {0.18f, 0.22f, 0.3f}},  // brick
      {{0.82f, 0.76f, 0.62f}, {0.2f, 0.25f, 0.32f}},  // sandstone
      {{0.6f, 0.6f, 0.62f}, {0.12f, 0.16f, 0.22f}},   // concrete
      {{0.35f, 0.45f, 0.55f}, {0.1f, 0.2f, 0.35f}},   // blue glass tower
      {{0.9f, 0.9f, 0.88f}, {0.25f, 0.3f, 0.35f}},    // white render
      {{0.5f, 0.38f, 0.28f}, {0.15f, 0.18f, 0.2f}},   // brown
  }};
  std::vector<int> facade_materials;
  for (size_t i = 0; i < facades.size(); ++i) {
    const double floor_height = 3.0 + 0.25 * static_cast<double>(i % 4);
    const double window_width = 0.45 + 0.05 * static_cast<double>(i);
    facade_materials.push_back(
        AddMaterial(d, Make(Pattern::kWindows, facades[i].first, facades[i].second, floor_height,
                            window_width, seed * 131 + i)));
  }
  const int roof_gravel =
      AddMaterial(d, Make(Pattern::kGrid, {0.55f, 0.53f, 0.5f}, {0.35f, 0.34f, 0.33f}, 2.0, 0.06));
  const int roof_checker =
      AddMaterial(d, Make(Pattern::kChecker, {0.3f, 0.32f, 0.35f}, {0.45f, 0.47f, 0.5f}, 1.5));
  const int roof_glyphs = AddMaterial(d, Make(Pattern::kGlyphs, {0.2f, 0.22f, 0.26f},
                                              {0.95f, 0.92f, 0.8f}, 1.2, 0.5, seed * 7 + 3));
  const int roof_stripes = AddMaterial(
      d, Make(Pattern::kStripes, {0.75f, 0.72f, 0.45f}, {0.25f, 0.25f, 0.22f}, 0.8, 0.3));
  const int billboard = AddMaterial(
      d, Make(Pattern::kGlyphs, {0.95f, 0.95f, 0.9f}, {0.7f, 0.1f, 0.1f}, 0.6, 0.5, seed + 99));
  const std::array<int, 4> roofs = {roof_gravel, roof_checker, roof_glyphs, roof_stripes};

  // One mesh per material keeps Embree's geometry count small. All meshes are
  // created before any reference into d.meshes is taken (push_back moves them).
  std::vector<int> mesh_of_material(d.materials.size(), -1);
  for (size_t m = 1; m < d.materials.size(); ++m) {
    mesh_of_material[m] = static_cast<int>(d.meshes.size());
    NewMesh(d, "buildings_" + std::to_string(m), static_cast<int>(m));
  }
  auto mesh_for = [&](int material) -> Mesh& { return d.meshes[mesh_of_material[material]]; };

  const auto intervals = BuildableIntervals();
  for (const auto& [x0, x1] : intervals) {
    for (const auto& [y0, y1] : intervals) {
      // Distance of the block from the centre: taller buildings downtown.
      const double r = std::hypot(0.5 * (x0 + x1), 0.5 * (y0 + y1)) / (kCityHalfExtent * 1.42);
      if (rng.Uniform() < 0.06) continue;  // an empty block (park)
      // Split the block into lots: 1-3 along x, 1-2 along y (more on long sides).
      const int nx = (x1 - x0) > 20 ? rng.Int(1, 3) : 1;
      const int ny = (y1 - y0) > 20 ? rng.Int(1, 2) : 1;
      for (int i = 0; i < nx; ++i) {
        for (int j = 0; j < ny; ++j) {
          const double lx0 = x0 + (x1 - x0) * i / nx, lx1 = x0 + (x1 - x0) * (i + 1) / nx;
          const double ly0 = y0 + (y1 - y0) * j / ny, ly1 = y0 + (y1 - y0) * (j + 1) / ny;
          const double inset = 1.0 + rng.Uniform(0, 1.0);
          const Eigen::Vector3d lo(lx0 + inset, ly0 + inset, 0);
          const double u = rng.Uniform();
          const double height_max = 60 - 35 * r;  // 60 m downtown, ~25 m at the edge
          const double height = std::clamp(5 + (height_max - 5) * std::pow(u, 1.2), 5.0, 60.0);
          const Eigen::Vector3d hi(lx1 - inset, ly1 - inset, height);
          const int facade =
              facade_materials[rng.Int(0, static_cast<int>(facade_materials.size()) - 1)];
          const int roof = roofs[rng.Int(0, 3)];
          const bool setback = height > 30 && rng.Uniform() < 0.6 && (hi.x() - lo.x()) > 10 &&
                               (hi.y() - lo.y()) > 10;
          if (setback) {
            // Podium to 55-70% of the height, a tower on top inset by 2-3 m.
            const double podium = std::round(height * rng.Uniform(0.55, 0.7));
            const double s = rng.Uniform(2.0, 3.0);
            internal::AddBox(mesh_for(facade), &mesh_for(roof), lo, {hi.x(), hi.y(), podium});
            internal::AddBox(mesh_for(facade), &mesh_for(roof), {lo.x() + s, lo.y() + s, podium},
                             {hi.x() - s, hi.y() - s, height});
          } else {
            internal::AddBox(mesh_for(facade), &mesh_for(roof), lo, hi);
          }
          // A rooftop billboard on some low buildings (text seen obliquely).
          if (!setback && height < 25 && rng.Uniform() < 0.25) {
            Mesh& sign = mesh_for(billboard);
            const double cx = 0.5 * (lo.x() + hi.x()), cy = 0.5 * (lo.y() + hi.y());
            const double half = std::min(4.0, 0.35 * (hi.x() - lo.x()));
            internal::AddBox(sign, nullptr, {cx - half, cy - 0.15, height},
                             {cx + half, cy + 0.15, height + 3.0});
          }
        }
      }
    }
  }
  return d;
}

// --- turntable objects ---------------------------------------------------------

constexpr double kStandTop = -0.25;  // z of the stand's top surface
constexpr double kStandBottom = -0.3;

void AddStand(SceneDescription& d, double radius, uint64_t seed) {
  const int top =
      AddMaterial(d, Make(Pattern::kChecker, {0.85f, 0.83f, 0.78f}, {0.25f, 0.28f, 0.35f}, 0.1));
  const int rim = AddMaterial(
      d, Make(Pattern::kGlyphs, {0.9f, 0.85f, 0.6f}, {0.15f, 0.1f, 0.1f}, 0.012, 0.5, seed + 5));
  NewMesh(d, "stand_top", top);
  NewMesh(d, "stand_rim", rim);
  Mesh& top_mesh = d.meshes[d.meshes.size() - 2];
  Mesh& rim_mesh = d.meshes.back();
  internal::AddCylinder(rim_mesh, &top_mesh, {0, 0}, radius, kStandBottom, kStandTop, 128);
}

// Newell's teapot scaled to ~1 m length, base on the stand, centred in x, y.
void AddTeapot(SceneDescription& d, const Eigen::Vector3d& offset, double yaw_rad, uint64_t seed) {
  const int body = AddMaterial(
      d, Make(Pattern::kGlyphs, {0.95f, 0.95f, 0.92f}, {0.1f, 0.2f, 0.6f}, 0.03, 0.5, seed + 11));
  Mesh& mesh = NewMesh(d, "teapot", body);
  constexpr double kScale = 0.2;
  constexpr double kCenterX = 0.2625;  // middle of Newell's x range [-3, 3.525]
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).matrix();
  auto to_world = [&](const std::array<double, 3>& p) {
    const Eigen::Vector3d local((p[0] - kCenterX) * kScale, p[1] * kScale,
                                p[2] * kScale + kStandTop);
    return Eigen::Vector3d(yaw * local + offset);
  };
  // Cylindrical uv around the teapot's vertical axis, metres: u = angle * 0.3 m,
  // v = height; continuous across the patches.
  auto uv = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d local = yaw.transpose() * (p - offset);
    return Eigen::Vector2d(std::atan2(local.y(), local.x()) * 0.3, local.z());
  };
  for (const auto& patch : kTeapotPatches) {
    std::array<Eigen::Vector3d, 16> control;
    for (int k = 0; k < 16; ++k) control[k] = to_world(kTeapotPoints[patch[k] - 1]);
    internal::AddBezierPatch(mesh, control, 14, uv);
  }
}

// A four-legged creature: head (sphere with eyes and a nose), body (ellipsoid),
// tail (tapered curved tube), facing +x, standing on the stand.
void AddFigure(SceneDescription& d, const Eigen::Vector3d& offset, double yaw_rad) {
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).matrix();
  const int fur =
      AddMaterial(d, Make(Pattern::kStripes, {0.9f, 0.6f, 0.2f}, {0.15f, 0.1f, 0.05f}, 0.06, 0.3));
  const int face =
      AddMaterial(d, Make(Pattern::kChecker, {0.95f, 0.85f, 0.7f}, {0.85f, 0.55f, 0.3f}, 0.05));
  const int dark = AddMaterial(d, Make(Pattern::kSolid, {0.05f, 0.05f, 0.05f}, {0, 0, 0}, 1));
  const int tail =
      AddMaterial(d, Make(Pattern::kGrid, {0.2f, 0.5f, 0.8f}, {0.95f, 0.95f, 0.95f}, 0.04, 0.25));
  const int legs =
      AddMaterial(d, Make(Pattern::kStripes, {0.3f, 0.25f, 0.2f}, {0.85f, 0.8f, 0.7f}, 0.05, 0.5));
  auto place = [&](Mesh& mesh, size_t first) {
    for (size_t i = first; i < mesh.positions.size(); ++i) {
      mesh.positions[i] = (yaw * mesh.positions[i].cast<double>() + offset).cast<float>();
    }
  };
  const double body_z = 0.05;
  {
    Mesh& m = NewMesh(d, "figure_body", fur);
    internal::AddEllipsoid(m, {0, 0, body_z}, {0.3, 0.15, 0.14}, 64, 32);
    place(m, 0);
  }
  {
    Mesh& m = NewMesh(d, "figure_head", face);
    internal::AddEllipsoid(m, {0.36, 0, body_z + 0.17}, {0.13, 0.12, 0.12}, 48, 24);
    internal::AddEllipsoid(m, {0.5, 0, body_z + 0.14}, {0.05, 0.045, 0.04}, 24, 12);  // snout
    place(m, 0);
  }
  {
    Mesh& m = NewMesh(d, "figure_eyes", dark);
    internal::AddEllipsoid(m, {0.46, 0.055, body_z + 0.21}, {0.022, 0.022, 0.022}, 16, 8);
    internal::AddEllipsoid(m, {0.46, -0.055, body_z + 0.21}, {0.022, 0.022, 0.022}, 16, 8);
    internal::AddEllipsoid(m, {0.55, 0, body_z + 0.15}, {0.015, 0.02, 0.015}, 16, 8);  // nose
    place(m, 0);
  }
  {
    Mesh& m = NewMesh(d, "figure_tail", tail);
    internal::AddTube(
        m,
        [&](double t) {  // from the rump, back and up in a curl
          const double a = 0.6 * kPi * t;
          return Eigen::Vector3d(-0.27 - 0.25 * std::sin(a), 0,
                                 body_z + 0.02 + 0.3 * (1 - std::cos(a)));
        },
        [](double t) { return 0.05 * (1 - t) + 0.008 * t; }, 24, 32);
    place(m, 0);
  }
  {
    Mesh& m = NewMesh(d, "figure_legs", legs);
    for (const double lx : {-0.18, 0.18}) {
      for (const double ly : {-0.08, 0.08}) {
        internal::AddCylinder(m, nullptr, {lx, ly}, 0.035, kStandTop, body_z - 0.05, 24);
      }
    }
    place(m, 0);
  }
}

SceneDescription MakeObjects(std::string_view name, uint64_t seed) {
  SceneDescription d;
  d.name = std::string(name);
  d.sky_rgb = {0.85f, 0.87f, 0.9f};
  if (name == "teapot") {
    AddStand(d, 0.8, seed);
    AddTeapot(d, {0, 0, 0}, 0, seed);
  } else if (name == "figure") {
    AddStand(d, 0.8, seed);
    AddFigure(d, {-0.05, 0, 0}, 0);
  } else {
    AddStand(d, 1.3, seed);
    AddTeapot(d, {-0.6, 0.1, 0}, 0.4, seed);
    AddFigure(d, {0.6, -0.1, 0}, -0.6);
  }
  return d;
}

}  // namespace

std::vector<std::string> BuiltinSceneNames() { return {"city", "teapot", "figure", "turntable"}; }

SceneDescription MakeBuiltinDescription(std::string_view name, uint64_t seed) {
  if (name == "city") return MakeCity(seed);
  if (name == "teapot" || name == "figure" || name == "turntable") return MakeObjects(name, seed);
  throw InputError("--scene: unknown built-in scene '" + std::string(name) +
                   "' (expected city, teapot, figure or turntable, or an .obj file)");
}

std::unique_ptr<Scene> MakeBuiltinScene(std::string_view name, uint64_t seed) {
  return std::make_unique<Scene>(MakeBuiltinDescription(name, seed));
}

}  // namespace rayspace::scene

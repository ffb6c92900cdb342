// Built-in scenes: extents as documented in scene.h, seeding, the parts the
// turntable figure must have, and the Utah teapot's shape.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

#include "base/error.h"
#include "scene/render_view.h"
#include "scene/scene.h"
#include "scene_test_util.h"

namespace rayspace::scene {
namespace {

Eigen::AlignedBox3d MeshBounds(const Mesh& mesh) {
  Eigen::AlignedBox3d box;
  for (const auto& p : mesh.positions) box.extend(p.cast<double>());
  return box;
}

TEST(BuiltinScenesTest, CityHasDocumentedExtentsAndVariedHeights) {
  const SceneDescription city = MakeBuiltinDescription("city", 1);
  double top = 0;
  std::set<int> heights_m;
  for (const Mesh& mesh : city.meshes) {
    if (mesh.positions.empty()) continue;
    const Eigen::AlignedBox3d box = MeshBounds(mesh);
    if (mesh.name == "ground") {
      EXPECT_EQ(box.min().z(), 0.0);
      EXPECT_EQ(box.max().z(), 0.0);
      EXPECT_LE(box.min().x(), -400.0);
      continue;
    }
    EXPECT_GE(box.min().x(), -100.0) << mesh.name;
    EXPECT_LE(box.max().x(), 100.0) << mesh.name;
    EXPECT_GE(box.min().y(), -100.0) << mesh.name;
    EXPECT_LE(box.max().y(), 100.0) << mesh.name;
    EXPECT_GE(box.min().z(), 0.0) << mesh.name;
    for (const auto& p : mesh.positions) heights_m.insert(static_cast<int>(p.z()));
    top = std::max(top, box.max().z());
  }
  EXPECT_LE(top, 63.0);  // 60 m towers plus 3 m rooftop billboards
  EXPECT_GE(top, 40.0);  // tall enough for strong parallax from 80 m
  EXPECT_GT(heights_m.size(), 20u);
}

TEST(BuiltinScenesTest, CityIsSeeded) {
  const SceneDescription a = MakeBuiltinDescription("city", 1);
  const SceneDescription b = MakeBuiltinDescription("city", 1);
  const SceneDescription c = MakeBuiltinDescription("city", 2);
  auto positions = [](const SceneDescription& d) {
    std::vector<float> all;
    for (const Mesh& m : d.meshes) {
      for (const auto& p : m.positions) all.insert(all.end(), {p.x(), p.y(), p.z()});
    }
    return all;
  };
  EXPECT_EQ(positions(a), positions(b));
  EXPECT_NE(positions(a), positions(c));
}

TEST(BuiltinScenesTest, CityFromTheRecommendedFlightShowsParallax) {
  // Nadir view from 80 m over the centre: depths span the ground (80 m) down to
  // tall roofs (< 40 m), and everything is covered (the ground extends far).
  const auto city = MakeBuiltinScene("city", 1);
  const calib::Camera camera =
      testing::LookAtCamera({0, 0, 80}, {0, 0, 0}, 128, 96, 60, Eigen::Vector3d::UnitY());
  const ViewRender render = RenderView(*city, camera, {1});
  double lo, hi;
  cv::minMaxLoc(render.depth, &lo, &hi);
  EXPECT_NEAR(hi, 80.0, 1e-3);
  EXPECT_LT(lo, 50.0);
  EXPECT_EQ(cv::countNonZero(render.alpha < 1.0f), 0);
}

TEST(BuiltinScenesTest, TeapotAndFigureFitTheirStand) {
  for (const std::string name : {"teapot", "figure", "turntable"}) {
    const SceneDescription d = MakeBuiltinDescription(name, 1);
    Eigen::AlignedBox3d objects;
    std::set<std::string> names;
    for (const Mesh& mesh : d.meshes) {
      names.insert(mesh.name);
      if (mesh.name.rfind("stand", 0) == 0) continue;
      objects.extend(MeshBounds(mesh));
    }
    const double stand = name == "turntable" ? 1.3 : 0.8;
    EXPECT_GE(objects.min().z(), -0.25 - 1e-6) << name;  // on or above the stand top
    EXPECT_LE(objects.max().z(), 0.5) << name;
    EXPECT_LE(objects.max().head<2>().cwiseAbs().maxCoeff(), stand) << name;
    EXPECT_LE(objects.min().head<2>().cwiseAbs().maxCoeff(), stand) << name;
    if (name != "teapot") {
      // The figure has distinct head, body and tail (the paper's faux animation).
      EXPECT_TRUE(names.count("figure_head") && names.count("figure_body") &&
                  names.count("figure_tail"))
          << name;
    }
  }
}

TEST(BuiltinScenesTest, TeapotHasNewellsProportions) {
  const SceneDescription d = MakeBuiltinDescription("teapot", 1);
  const auto it = std::find_if(d.meshes.begin(), d.meshes.end(),
                               [](const Mesh& m) { return m.name == "teapot"; });
  ASSERT_NE(it, d.meshes.end());
  const Eigen::AlignedBox3d box = MeshBounds(*it);
  // Newell's data spans x in [-3, 3.525] (handle to spout tip), y in [-2, 2],
  // z in [0, 3.15]; scaled by 0.2 and based on the stand top (z = -0.25). The
  // tessellated surface lies within its control hull and reaches the extremes
  // that are patch corners (body sides, base, lid knob top); the handle's and the
  // spout's outermost control points are off the surface (surface ~6.43 units).
  EXPECT_LE(box.max().x() - box.min().x(), 0.2 * 6.525);
  EXPECT_GE(box.max().x() - box.min().x(), 0.2 * 6.3);
  EXPECT_NEAR(box.max().y() - box.min().y(), 0.2 * 4.0, 0.01);
  EXPECT_NEAR(box.min().z(), -0.25, 1e-6);
  EXPECT_NEAR(box.max().z(), -0.25 + 0.2 * 3.15, 1e-6);
  EXPECT_EQ(it->triangles.size(), 32u * 14 * 14 * 2);
  // Closed enough to ray trace: rays towards the body's centre from all around hit it.
  const Scene scene(MakeBuiltinDescription("teapot", 1));
  for (int k = 0; k < 36; ++k) {
    const double a = k * M_PI / 18;
    const Eigen::Vector3d origin(3 * std::cos(a), 3 * std::sin(a), 0.0);
    const auto hit = scene.Intersect({origin, Eigen::Vector3d(0, 0, 0.0) - origin});
    ASSERT_TRUE(hit.has_value()) << k;
    EXPECT_EQ(scene.description().meshes[hit->mesh].name, "teapot") << k;
    // Body radius at its widest 0.2 * 2.0 = 0.4 m; spout (+x) and handle (-x) stick out.
    // The body axis is at x = -0.2 * 0.2625 (the x range is centred).
    const Eigen::Vector2d radial = hit->position.head<2>() - Eigen::Vector2d(-0.2 * 0.2625, 0);
    if (std::abs(std::sin(a)) > 0.5) {
      EXPECT_LT(radial.norm(), 0.4 + 1e-3) << k;
      EXPECT_GT(radial.norm(), 0.38) << k;
    }
  }
}

TEST(BuiltinScenesTest, UnknownNameIsAnInputError) {
  EXPECT_THROW(MakeBuiltinScene("castle", 1), InputError);
  EXPECT_EQ(BuiltinSceneNames().size(), 4u);
}

}  // namespace
}  // namespace rayspace::scene

// Ray/mesh intersection and shading against analytic answers.
#include "scene/scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "scene/mesh_builder.h"

namespace rayspace::scene {
namespace {

// Embree intersects in float, Scene refines in double on the hit triangle, so
// hits agree with the analytic answer to double rounding of the float vertex
// coordinates (exact here: all test vertices are representable in float).
constexpr double kExact = 1e-9;

Material Solid(Eigen::Vector3f rgb, bool lit = false) {
  Material m;
  m.base_rgb = rgb;
  m.lit = lit;
  return m;
}

SceneDescription PlaneScene(double half, bool lit = false) {
  SceneDescription d;
  d.name = "plane";
  d.materials.push_back(Solid({0.5f, 0.25f, 1.0f}, lit));
  Mesh mesh;
  internal::AddQuad(mesh, {-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0},
                    {-half, -half}, {half, -half}, {half, half}, {-half, half});
  d.meshes.push_back(mesh);
  return d;
}

TEST(SceneTest, PlaneHitMatchesAnalyticRayPlaneIntersection) {
  const Scene scene(PlaneScene(100));
  const Eigen::Vector3d origin(3, -4, 50);
  for (const Eigen::Vector3d& direction :
       {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0.3, -0.2, -1),
        Eigen::Vector3d(-1, 0.5, -0.7)}) {
    const auto hit = scene.Intersect({origin, direction});
    ASSERT_TRUE(hit.has_value());
    const double t = origin.z() / -direction.z();  // z(t) = 50 + t dz = 0
    EXPECT_NEAR(hit->t, t, kExact * t);
    EXPECT_TRUE(hit->position.isApprox(origin + t * direction, kExact));
    EXPECT_NEAR(hit->normal.z(), 1.0, kExact);          // faces the ray (from above)
    EXPECT_NEAR(hit->uv.x(), hit->position.x(), 1e-6);  // uv = world xy on this quad
    EXPECT_NEAR(hit->uv.y(), hit->position.y(), 1e-6);
  }
  // From below, the normal faces the ray: two-sided.
  const auto below = scene.Intersect({{0, 0, -5}, {0, 0, 1}});
  ASSERT_TRUE(below.has_value());
  EXPECT_NEAR(below->normal.z(), -1.0, kExact);
  EXPECT_NEAR(below->t, 5.0, kExact);
  // Away from the plane, parallel to it, outside it: misses.
  EXPECT_FALSE(scene.Intersect({origin, {0, 0, 1}}).has_value());
  EXPECT_FALSE(scene.Intersect({origin, {1, 0, 0}}).has_value());
  EXPECT_FALSE(scene.Intersect({{150, 0, 10}, {0, 0, -1}}).has_value());
}

TEST(SceneTest, BoxFacesHitAtAnalyticDistances) {
  SceneDescription d;
  d.materials.push_back(Solid({1, 1, 1}));
  Mesh walls;
  const Eigen::Vector3d lo(1, 3, 0), hi(2, 5, 4);
  internal::AddBox(walls, nullptr, lo, hi);
  d.meshes.push_back(walls);
  const Scene scene(std::move(d));
  struct Case {
    Eigen::Vector3d origin, direction;
    double t;
    Eigen::Vector3d normal;
  };
  const std::vector<Case> cases = {
      {{-3, 4, 2}, {1, 0, 0}, 4, {-1, 0, 0}},     // west wall x = 1
      {{7, 4, 2}, {-2, 0, 0}, 2.5, {1, 0, 0}},    // east wall x = 2, direction length 2
      {{1.5, 0, 1}, {0, 1, 0}, 3, {0, -1, 0}},    // south wall y = 3
      {{1.5, 9, 1}, {0, -1, 0}, 4, {0, 1, 0}},    // north wall y = 5
      {{1.5, 4, 10}, {0, 0, -1}, 6, {0, 0, 1}},   // roof z = 4
      {{1.5, 4, 2}, {1, 0, 0}, 0.5, {-1, 0, 0}},  // from inside: the east wall, facing back
  };
  for (const Case& c : cases) {
    const auto hit = scene.Intersect({c.origin, c.direction});
    ASSERT_TRUE(hit.has_value()) << c.origin.transpose();
    EXPECT_NEAR(hit->t, c.t, kExact);
    EXPECT_TRUE(hit->normal.isApprox(c.normal, kExact)) << hit->normal.transpose();
  }
  // Just past a corner: a miss (no bottom face, so from below upwards it enters).
  EXPECT_FALSE(scene.Intersect({{2.01, 0, 1}, {0, 1, 0}}).has_value());
  const auto from_below = scene.Intersect({{1.5, 4, -1}, {0, 0, 1}});
  ASSERT_TRUE(from_below.has_value());
  EXPECT_NEAR(from_below->t, 5.0, kExact);  // through the open bottom to the roof
}

TEST(SceneTest, SphereMeshHitsWithinTessellationError) {
  SceneDescription d;
  d.materials.push_back(Solid({1, 1, 1}));
  Mesh mesh;
  const Eigen::Vector3d center(10, -5, 3);
  const double radius = 2;
  const int segments = 128, rings = 64;
  internal::AddEllipsoid(mesh, center, Eigen::Vector3d::Constant(radius), segments, rings);
  d.meshes.push_back(mesh);
  const Scene scene(std::move(d));
  // An inscribed polyhedron: every hit lies between the sphere and the
  // inscribed radius r cos(pi/segments) cos(pi/(2 rings)) (half the longitude
  // and latitude step), and its normal within the step angle of the radial.
  const double inner =
      radius * std::cos(std::numbers::pi / segments) * std::cos(std::numbers::pi / (2 * rings));
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  int hits = 0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d toward = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
    const Eigen::Vector3d origin = center + 20 * toward;
    // Aim at the centre, offset by up to 0.9 radius sideways.
    Eigen::Vector3d side =
        toward.cross(Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng))).normalized();
    const double offset = 0.9 * radius * std::uniform_real_distribution<double>(0, 1)(rng);
    const Eigen::Vector3d target = center + offset * side;
    const auto hit = scene.Intersect({origin, target - origin});
    ASSERT_TRUE(hit.has_value()) << i;
    ++hits;
    const double distance = (hit->position - center).norm();
    EXPECT_LE(distance, radius * (1 + 1e-9));
    EXPECT_GE(distance, inner * (1 - 1e-9));
    const Eigen::Vector3d radial = (hit->position - center).normalized();
    EXPECT_GT(hit->normal.dot(radial), std::cos(2 * std::numbers::pi / rings));
    // The analytic sphere hit along the same ray bounds t from below.
    const Eigen::Vector3d dir = (target - origin).normalized();
    const Eigen::Vector3d oc = origin - center;
    const double b = oc.dot(dir), c = oc.squaredNorm() - radius * radius;
    const double t_sphere = -b - std::sqrt(b * b - c);
    EXPECT_GE(hit->t * (target - origin).norm(), t_sphere - 1e-9);
  }
  EXPECT_EQ(hits, 500);
  // Rays passing 1.01 radii from the centre miss.
  EXPECT_FALSE(
      scene.Intersect({center + Eigen::Vector3d(-20, 1.01 * radius, 0), {1, 0, 0}}).has_value());
}

TEST(SceneTest, SampleReportsHitsMissesAndInvalidRays) {
  const Scene scene(PlaneScene(10));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<glc::Ray> rays = {
      {{0, 0, 4}, {0, 0, -1}},    // hit at t = 4
      {{0, 0, 4}, {0, 0, -2}},    // same point, t = 2 (direction not unit)
      {{0, 0, 4}, {0, 0, 1}},     // miss
      {{0, 0, 4}, {0, 0, 0}},     // zero direction: miss
      {{nan, 0, 4}, {0, 0, -1}},  // non-finite: miss
  };
  std::vector<RaySample> out(rays.size());
  scene.Sample(rays, out);
  EXPECT_EQ(out[0].alpha, 1.0f);
  EXPECT_FLOAT_EQ(out[0].depth, 4.0f);
  EXPECT_TRUE(out[0].rgb.isApprox(Eigen::Vector3f(0.5f, 0.25f, 1.0f)));  // unlit: albedo
  EXPECT_FLOAT_EQ(out[1].depth, 2.0f);
  for (size_t i = 2; i < rays.size(); ++i) {
    EXPECT_EQ(out[i].alpha, 0.0f) << i;
    EXPECT_EQ(out[i].depth, 0.0f) << i;
    EXPECT_TRUE(out[i].rgb.isApprox(scene.description().sky_rgb)) << i;
  }
}

TEST(SceneTest, LambertShadingUsesTheFixedSun) {
  SceneDescription d = PlaneScene(10, /*lit=*/true);
  d.sun_direction = Eigen::Vector3d(0, 0.6, 0.8);  // cos = 0.8 to the plane normal
  d.ambient = 0.25f;
  const Scene scene(std::move(d));
  std::vector<glc::Ray> rays = {{{0, 0, 4}, {0, 0, -1}}, {{0, 0, -4}, {0, 0, 1}}};
  std::vector<RaySample> out(2);
  scene.Sample(rays, out);
  const float light = 0.25f + 0.75f * 0.8f;
  EXPECT_TRUE(out[0].rgb.isApprox(light * Eigen::Vector3f(0.5f, 0.25f, 1.0f), 1e-6f));
  // From below the normal faces down, away from the sun: ambient only.
  EXPECT_TRUE(out[1].rgb.isApprox(0.25f * Eigen::Vector3f(0.5f, 0.25f, 1.0f), 1e-6f));
}

TEST(SceneTest, SampleIsIndependentOfBatching) {
  const auto scene = MakeBuiltinScene("city", 3);
  std::vector<glc::Ray> rays;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 1000; ++i) {
    rays.push_back({{u(rng) * 100, u(rng) * 100, 90}, {u(rng), u(rng), -1.5}});
  }
  std::vector<RaySample> all(rays.size()), one(1);
  scene->Sample(rays, all);
  int hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    scene->Sample(std::span(&rays[i], 1), one);
    EXPECT_EQ(one[0].rgb, all[i].rgb);
    EXPECT_EQ(one[0].depth, all[i].depth);
    hits += all[i].alpha > 0;
    // Intersect agrees with Sample.
    const auto hit = scene->Intersect(rays[i]);
    ASSERT_EQ(hit.has_value(), all[i].alpha > 0);
    if (hit) {
      EXPECT_FLOAT_EQ(static_cast<float>(hit->t), all[i].depth);
    }
  }
  EXPECT_GT(hits, 900);  // steep rays from 90 m over the city mostly hit
}

}  // namespace
}  // namespace rayspace::scene

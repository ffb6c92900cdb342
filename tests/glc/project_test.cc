#include "glc/project.h"

#include <gtest/gtest.h>

#include <random>

#include "glc/classify.h"
#include "tests/glc/glc_cases.h"
#include "tests/glc/glc_test_util.h"

namespace rayspace::glc {
namespace {

using testing::PointLineDistance;
using testing::RandomGlc;
using testing::RandomSimilarity;
using testing::Transformed;

// Away from the roots the 2x2 solve loses at most a few digits.
constexpr double kRoundTripTolerance = 1e-8;

Eigen::Vector3d PointOnRay(const Glc& glc, const Eigen::Vector4d& stuv, double z_frame) {
  const Eigen::Vector2d xy = stuv.tail<2>() + z_frame * (stuv.head<2>() - stuv.tail<2>());
  return WorldFromFrame(glc.frame, Eigen::Vector3d(xy.x(), xy.y(), z_frame));
}

TEST(ProjectTest, RoundTripForEveryType) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (GlcType type : kAllGlcTypes) {
    if (type == GlcType::kEpi) continue;
    for (int trial = 0; trial < 100; ++trial) {
      Glc glc = RandomGlc(type, rng, trial % 2 == 0);
      if (trial % 3 == 0) glc = Transformed(glc, RandomSimilarity(rng, trial % 4 ? 1e-3 : 1e3));
      const Classification c = Classify(glc);
      const double a = unit(rng), b = unit(rng);
      double z = 3 * unit(rng);
      // Keep away from the degenerate depths.
      bool near_root = false;
      for (int r = 0; r < c.root_count; ++r) near_root |= std::abs(z - c.roots[r]) < 0.05;
      if (near_root) continue;
      const Eigen::Vector3d point = PointOnRay(glc, RayAt(glc, a, b), z);
      const std::optional<Projection> p = Project(glc, point);
      ASSERT_TRUE(p.has_value()) << ToString(type);
      EXPECT_NEAR(p->a, a, kRoundTripTolerance * 10) << ToString(type);
      EXPECT_NEAR(p->b, b, kRoundTripTolerance * 10) << ToString(type);
      const double scale = glc.frame.spacing * (1 + std::abs(z)) * 10;
      EXPECT_LT(PointLineDistance(point, p->ray), kRoundTripTolerance * scale);
      // The ray is the GLC's ray at (a, b).
      const Ray expected = FromTwoPlane(glc.frame, RayAt(glc, p->a, p->b));
      EXPECT_LT((expected.origin - p->ray.origin).norm(), 1e-12 * scale);
    }
  }
}

TEST(ProjectTest, ArbitraryPointsLieOnTheirRay) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Glc glc = RandomGlc(GlcType::kBilinear, rng, false);
    const Eigen::Vector3d point(5 * unit(rng), 5 * unit(rng), 5 * unit(rng));
    const std::optional<Projection> p = Project(glc, point);
    if (!p) continue;  // a bilinear camera has no degenerate depth, but be safe
    EXPECT_LT(PointLineDistance(point, p->ray), 1e-8 * (1 + point.norm()));
  }
}

TEST(ProjectTest, PointsOnTheSingularSetHaveNoUniqueRay) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    for (GlcType type :
         {GlcType::kPinhole, GlcType::kXslit, GlcType::kPushbroom, GlcType::kPencil}) {
      const Glc glc = RandomGlc(type, rng, true);
      const Classification c = Classify(glc);
      if (c.center) {
        EXPECT_FALSE(Project(glc, *c.center).has_value());
        // Off the centre, at its depth: no ray reaches it either.
        EXPECT_FALSE(Project(glc, *c.center + Eigen::Vector3d(0.3, -0.2, 0)).has_value());
      }
      for (const Line& slit : c.slits) {
        const Eigen::Vector3d on_slit = slit.point + 2 * unit(rng) * slit.direction;
        EXPECT_FALSE(Project(glc, on_slit).has_value()) << ToString(type);
      }
    }
  }
  // EPI: the triangle is a segment at every depth.
  const Glc epi = RandomGlc(GlcType::kEpi, rng, true);
  EXPECT_FALSE(Project(epi, Eigen::Vector3d(0.1, 0.7, 0.3)).has_value());
}

// ProjectPoint: the `glc project` answer.

Eigen::Vector3d Unit(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

// A unit world vector perpendicular to `d`.
Eigen::Vector3d Perpendicular(const Eigen::Vector3d& d, std::mt19937_64& rng) {
  const Eigen::Vector3d u = d.normalized();
  Eigen::Vector3d v = Unit(rng);
  v -= v.dot(u) * u;
  return v.normalized();
}

TEST(ProjectPointTest, RayPointsRoundTripForEveryType) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (GlcType type : kAllGlcTypes) {
    if (type == GlcType::kEpi) continue;
    int checked = 0;
    for (int trial = 0; trial < 100; ++trial) {
      Glc glc = RandomGlc(type, rng, trial % 2 == 0);
      if (trial % 3 == 0) glc = Transformed(glc, RandomSimilarity(rng, trial % 4 ? 1e-3 : 1e3));
      const Classification c = Classify(glc);
      ASSERT_EQ(c.type, type);
      const double a = 2 * unit(rng), b = 2 * unit(rng);
      const double z = 3 * unit(rng);
      bool near_root = false;
      for (int r = 0; r < c.root_count; ++r) near_root |= std::abs(z - c.roots[r]) < 0.05;
      if (near_root) continue;
      const Eigen::Vector3d point = PointOnRay(glc, RayAt(glc, a, b), z);
      const PointProjection p = ProjectPoint(glc, c, point);
      ASSERT_EQ(p.status, PointStatus::kUnique) << ToString(type) << " trial " << trial;
      EXPECT_NEAR(p.projection.a, a, 1e-9) << ToString(type);
      EXPECT_NEAR(p.projection.b, b, 1e-9) << ToString(type);
      ++checked;
    }
    EXPECT_GT(checked, 80) << ToString(type);
  }
}

TEST(ProjectPointTest, TypesWithoutSingularSetProjectEveryPoint) {
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (GlcType type : {GlcType::kOrthographic, GlcType::kTwistedOrthographic, GlcType::kBilinear}) {
    for (int trial = 0; trial < 100; ++trial) {
      const Glc glc = RandomGlc(type, rng, trial % 2 == 0);
      const Classification c = Classify(glc);
      const Eigen::Vector3d point(3 * unit(rng), 3 * unit(rng), 3 * unit(rng));
      const PointProjection p = ProjectPoint(glc, c, point);
      // A point far off to the side of a twisted orthographic or bilinear camera
      // may need a ray beyond the 89.999 degree limit; none here at this size.
      ASSERT_EQ(p.status, PointStatus::kUnique) << ToString(type);
      EXPECT_LT(PointLineDistance(point, p.projection.ray), 1e-9 * (1 + point.norm()));
    }
  }
}

TEST(ProjectPointTest, PointsOnTheSingularSetAreSingular) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 60; ++trial) {
    for (GlcType type :
         {GlcType::kPinhole, GlcType::kXslit, GlcType::kPushbroom, GlcType::kPencil}) {
      Glc glc = RandomGlc(type, rng, trial % 2 == 0);
      if (trial % 3 == 0) glc = Transformed(glc, RandomSimilarity(rng, trial % 4 ? 1e-3 : 1e3));
      const Classification c = Classify(glc);
      ASSERT_EQ(c.type, type);
      const double size = glc.frame.spacing;
      if (c.center) {
        const PointProjection p = ProjectPoint(glc, c, *c.center);
        EXPECT_EQ(p.status, PointStatus::kSingular);
        EXPECT_EQ(p.singular, SingularSet::kCenter);
        // Off the centre at its depth: every ray there passes through the centre.
        const Eigen::Vector3d normal = glc.frame.world_from_frame.linear().col(2);
        const Eigen::Vector3d off = *c.center + 0.3 * size * Perpendicular(normal, rng);
        EXPECT_EQ(ProjectPoint(glc, c, off).status, PointStatus::kNoRay);
      }
      for (size_t i = 0; i < c.slits.size(); ++i) {
        const Line& slit = c.slits[i];
        const Eigen::Vector3d on = slit.point + 2 * size * unit(rng) * slit.direction;
        const PointProjection p = ProjectPoint(glc, c, on);
        EXPECT_EQ(p.status, PointStatus::kSingular) << ToString(type) << " trial " << trial;
        EXPECT_EQ(p.singular, SingularSet::kSlit);
        EXPECT_EQ(p.slit, static_cast<int>(i));
        // Beside the slit at its depth (slits are parallel to the planes).
        const Eigen::Vector3d normal = glc.frame.world_from_frame.linear().col(2);
        const Eigen::Vector3d beside = on + 0.3 * size * normal.cross(slit.direction).normalized();
        EXPECT_EQ(ProjectPoint(glc, c, beside).status, PointStatus::kNoRay)
            << ToString(type) << " trial " << trial;
      }
    }
  }
}

// Points on a ray, close to a slit's or the centre's depth: still that ray.
TEST(ProjectPointTest, PointsNearTheSingularSetRoundTrip) {
  std::mt19937_64 rng(24);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    for (GlcType type :
         {GlcType::kPinhole, GlcType::kXslit, GlcType::kPushbroom, GlcType::kPencil}) {
      const Glc glc = RandomGlc(type, rng, trial % 2 == 0);
      const Classification c = Classify(glc);
      const double a = unit(rng), b = unit(rng);
      const Eigen::Vector4d stuv = RayAt(glc, a, b);
      for (int r = 0; r < c.root_count; ++r) {
        // The pencil's double root makes the triangle's area quadratic in the
        // distance: (a, b) are conditioned as 1 / distance^2 there.
        const bool double_root = type == GlcType::kPencil;
        for (double offset : {1e-2, 1e-3, 1e-4, 1e-6}) {
          if (double_root && offset < 1e-3) continue;
          const double z = c.roots[r] + (unit(rng) > 0 ? offset : -offset);
          const Eigen::Vector3d point = PointOnRay(glc, stuv, z);
          const PointProjection p = ProjectPoint(glc, c, point);
          ASSERT_EQ(p.status, PointStatus::kUnique)
              << ToString(type) << " trial " << trial << " offset " << offset;
          const double tolerance = double_root ? 1e-12 / (offset * offset) : 1e-12 / offset;
          EXPECT_NEAR(p.projection.a, a, tolerance) << ToString(type) << " offset " << offset;
          EXPECT_NEAR(p.projection.b, b, tolerance) << ToString(type) << " offset " << offset;
          EXPECT_LT(PointLineDistance(point, p.projection.ray), 1e-9)
              << ToString(type) << " trial " << trial << " offset " << offset;
        }
      }
    }
  }
}

TEST(ProjectPointTest, EpiPointsAreOnItsPlaneOrReachNoRay) {
  std::mt19937_64 rng(25);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    Glc glc = RandomGlc(GlcType::kEpi, rng, trial % 2 == 0);
    if (trial % 3 == 0) glc = Transformed(glc, RandomSimilarity(rng, trial % 4 ? 1e-3 : 1e3));
    const Classification c = Classify(glc);
    ASSERT_EQ(c.type, GlcType::kEpi);
    const Eigen::Vector3d in_plane = PointOnRay(glc, RayAt(glc, unit(rng), unit(rng)), unit(rng));
    const PointProjection p = ProjectPoint(glc, c, in_plane);
    EXPECT_EQ(p.status, PointStatus::kSingular);
    EXPECT_EQ(p.singular, SingularSet::kEpiPlane);
    // The plane's normal: perpendicular to two generators.
    const std::array<Ray, 3> rays = testing::WorldRays(glc);
    Eigen::Vector3d n = rays[0].direction.cross(rays[1].origin - rays[0].origin);
    if (n.norm() < 1e-9 * rays[0].direction.norm()) n = rays[0].direction.cross(rays[1].direction);
    const Eigen::Vector3d off = in_plane + 1e-3 * glc.frame.spacing * n.normalized();
    EXPECT_EQ(ProjectPoint(glc, c, off).status, PointStatus::kNoRay);
  }
}

}  // namespace
}  // namespace rayspace::glc

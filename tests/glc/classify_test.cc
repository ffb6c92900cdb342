#include "glc/classify.h"

#include <gtest/gtest.h>

#include <random>

#include "base/error.h"
#include "tests/glc/glc_cases.h"
#include "tests/glc/glc_test_util.h"

namespace rayspace::glc {
namespace {

using testing::GlcFromField;
using testing::GlcFromWorld;
using testing::LineLineDistance;
using testing::PointLineDistance;
using testing::RandomGlc;
using testing::WorldRays;

// Geometry checks: the reported singular set lies on every generator. Relative to
// the distance between the checked objects (slits can be far away), 1e-7: the
// conditioning of an xslit with close eigenvalues costs a few digits.
constexpr double kGeometryTolerance = 1e-7;

void ExpectSingularGeometryOnGenerators(const Glc& glc, const Classification& c) {
  const std::array<Ray, 3> rays = WorldRays(glc);
  double size = 1e-300;
  for (const Ray& r : rays) size = std::max(size, (r.origin - rays[0].origin).norm());
  size = std::max(size, glc.frame.spacing);
  for (const Ray& r : rays) {
    if (c.center) {
      EXPECT_LT(PointLineDistance(*c.center, r),
                kGeometryTolerance * (size + (*c.center - r.origin).norm()));
    }
    if (c.direction) {
      EXPECT_LT(c.direction->cross(r.direction.normalized()).norm(), kGeometryTolerance);
    }
    for (const Line& slit : c.slits) {
      EXPECT_NEAR(slit.direction.norm(), 1.0, 1e-12);
      EXPECT_LT(LineLineDistance(slit.point, slit.direction, r.origin, r.direction),
                kGeometryTolerance * (size + (slit.point - r.origin).norm()));
    }
  }
  switch (c.type) {
    case GlcType::kPinhole:
      EXPECT_TRUE(c.center.has_value());
      EXPECT_TRUE(c.slits.empty());
      break;
    case GlcType::kOrthographic:
      EXPECT_TRUE(c.direction.has_value());
      break;
    case GlcType::kXslit:
      EXPECT_EQ(c.slits.size(), 2u);
      break;
    case GlcType::kPushbroom:
    case GlcType::kPencil:
      EXPECT_EQ(c.slits.size(), 1u);
      break;
    default:
      EXPECT_FALSE(c.center || c.direction);
      EXPECT_TRUE(c.slits.empty());
  }
}

TEST(ClassifyTest, HandWorkedPinhole) {
  // Slopes (s-u, t-v) = (u,v) + (1, 2): at depth z the ray is at (1+z)(u,v) + z(1,2),
  // so every ray passes through (-1, -2, -1).
  const Glc glc =
      GlcFromField(Eigen::Matrix2d::Identity(), Eigen::Vector2d(1, 2),
                   {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1)});
  // Paper eq. 2-3 literally: A = det[s-u t-v 1] = 1 (slopes (1,2),(2,2),(1,3)),
  // C = det[u v 1] = 1, B = det[s v 1] - det[t u 1] - 2C = 2: (l + 1)^2 = 0.
  const CharacteristicCoefficients k = CharacteristicEquation(glc);
  EXPECT_DOUBLE_EQ(k.a, 1.0);
  EXPECT_DOUBLE_EQ(k.b, 2.0);
  EXPECT_DOUBLE_EQ(k.c, 1.0);
  EXPECT_DOUBLE_EQ(EdgeParallelResidual(glc), 0.0);
  const Classification c = Classify(glc);
  EXPECT_EQ(c.type, GlcType::kPinhole);
  ASSERT_TRUE(c.center);
  EXPECT_NEAR((*c.center - Eigen::Vector3d(-1, -2, -1)).norm(), 0.0, 1e-12);
  ASSERT_EQ(c.root_count, 1);
  EXPECT_NEAR(c.roots[0], -1.0, 1e-12);
}

TEST(ClassifyTest, HandWorkedXslit) {
  // Rays through the slit {z = 1, y = 0} and the slit {z = 2, x = 0}: from (a, 0, 1)
  // to (0, b, 2) gives the ray (u,v) = (2a, -b), slope (-a, b).
  std::array<Eigen::Vector4d, 3> rays;
  const double ab[3][2] = {{1, 1}, {-1, 2}, {2, -1}};
  for (int i = 0; i < 3; ++i) {
    const double a = ab[i][0], b = ab[i][1];
    rays[i] << 2 * a - a, -b + b, 2 * a, -b;
  }
  Glc glc;
  glc.rays = rays;
  const Classification c = Classify(glc);
  EXPECT_EQ(c.type, GlcType::kXslit);
  ASSERT_EQ(c.root_count, 2);
  EXPECT_NEAR(c.roots[0], 1.0, 1e-12);
  EXPECT_NEAR(c.roots[1], 2.0, 1e-12);
  ASSERT_EQ(c.slits.size(), 2u);
  EXPECT_NEAR(c.slits[0].point.z(), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(c.slits[0].direction.x()), 1.0, 1e-12);
  EXPECT_NEAR(c.slits[1].point.z(), 2.0, 1e-12);
  EXPECT_NEAR(std::abs(c.slits[1].direction.y()), 1.0, 1e-12);
  // The literal eq. 2-3 coefficients have the same roots.
  const CharacteristicCoefficients k = CharacteristicEquation(glc);
  EXPECT_NEAR(k.a * 1 + k.b * 1 + k.c, 0.0, 1e-9 * std::abs(k.c));
  EXPECT_NEAR(k.a * 4 + k.b * 2 + k.c, 0.0, 1e-9 * std::abs(k.c));
  ExpectSingularGeometryOnGenerators(glc, c);
}

TEST(ClassifyTest, RandomGlcsOfEveryTypeAreClassified) {
  std::mt19937_64 rng(20041);
  for (GlcType type : kAllGlcTypes) {
    for (int trial = 0; trial < 200; ++trial) {
      const Glc glc = RandomGlc(type, rng, /*integer=*/false);
      const Classification c = Classify(glc);
      ASSERT_EQ(c.type, type) << ToString(type) << " trial " << trial;
      ExpectSingularGeometryOnGenerators(glc, c);
      // Reported roots are roots of the literal characteristic equation (eq. 1-3).
      const CharacteristicCoefficients k = CharacteristicEquation(glc);
      const double scale = std::abs(k.a) + std::abs(k.b) + std::abs(k.c);
      for (int r = 0; r < c.root_count; ++r) {
        const double l = c.roots[r];
        EXPECT_NEAR((k.a * l + k.b) * l + k.c, 0.0, 1e-8 * scale * (1 + l * l)) << ToString(type);
      }
    }
  }
}

TEST(ClassifyTest, GeometricConstructions) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> real(-1.0, 1.0);
  auto random_vector = [&] { return Eigen::Vector3d(real(rng), real(rng), real(rng)); };
  const Eigen::Vector3d normal(0.2, -0.1, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    // Pinhole: rays from one centre (like a calibrated camera's pixel rays).
    const Eigen::Vector3d centre = 5 * random_vector();
    std::array<Ray, 3> rays;
    for (Ray& r : rays) r = {centre, normal + 0.5 * random_vector()};
    Glc glc = GlcFromWorld(rays, normal, centre + random_vector());
    Classification c = Classify(glc);
    ASSERT_EQ(c.type, GlcType::kPinhole);
    EXPECT_LT((*c.center - centre).norm(), 1e-9 * (1 + centre.norm()));
    // Same rays in a frame whose uv plane passes through the centre itself.
    c = Classify(GlcFromWorld(rays, normal, centre));
    ASSERT_EQ(c.type, GlcType::kPinhole);
    EXPECT_LT((*c.center - centre).norm(), 1e-9 * (1 + centre.norm()));

    // Orthographic: parallel rays.
    const Eigen::Vector3d direction = normal + 0.5 * random_vector();
    for (Ray& r : rays) r = {5 * random_vector(), direction};
    glc = GlcFromWorld(rays, normal);
    c = Classify(glc);
    ASSERT_EQ(c.type, GlcType::kOrthographic);
    EXPECT_LT(c.direction->cross(direction.normalized()).norm(), 1e-12);

    // Pushbroom: rays through a line, each parallel to a fixed plane (normal w).
    const Eigen::Vector3d slit_point = random_vector();
    const Eigen::Vector3d slit_direction = random_vector();
    const Eigen::Vector3d w = random_vector().normalized();
    for (Ray& r : rays) {
      Eigen::Vector3d d = normal + 0.5 * random_vector();
      d -= d.dot(w) * w;
      r = {slit_point + real(rng) * 3 * slit_direction, d};
    }
    glc = GlcFromWorld(rays, normal);
    c = Classify(glc);
    ASSERT_EQ(c.type, GlcType::kPushbroom) << trial;
    ExpectSingularGeometryOnGenerators(glc, c);

    // EPI: lines in one plane.
    const Eigen::Vector3d plane_point = random_vector();
    const Eigen::Vector3d e1 = Eigen::Vector3d(1, 0, 0) + 0.3 * random_vector();
    const Eigen::Vector3d e2 = normal + 0.3 * random_vector();
    for (Ray& r : rays) {
      r = {plane_point + 2 * real(rng) * e1 + 2 * real(rng) * e2,
           real(rng) * e1 + (1.5 + real(rng)) * e2};
    }
    c = Classify(GlcFromWorld(rays, normal));
    ASSERT_EQ(c.type, GlcType::kEpi) << trial;
  }
}

TEST(ClassifyTest, CollinearGeneratorsDefineNoGlc) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> real(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    Glc glc;
    const Eigen::Vector4d r1(real(rng), real(rng), real(rng), real(rng));
    const Eigen::Vector4d r2(real(rng), real(rng), real(rng), real(rng));
    glc.rays = {r1, r2, r1 + 3 * real(rng) * (r2 - r1)};
    EXPECT_FALSE(TryClassify(glc).has_value());
    EXPECT_THROW(Classify(glc), InputError);
    glc.rays = {r1, r1, r1};  // one ray three times
    EXPECT_FALSE(TryClassify(glc).has_value());
    // A flat fan: three rays through one point in one plane.
    std::array<Ray, 3> rays;
    const Eigen::Vector3d p(real(rng), real(rng), real(rng));
    for (Ray& r : rays) r = {p, Eigen::Vector3d(real(rng), 0.0, 1.0)};
    EXPECT_FALSE(TryClassify(GlcFromWorld(rays, Eigen::Vector3d::UnitZ())).has_value());
    // Parallel rays in one plane.
    for (Ray& r : rays)
      r = {Eigen::Vector3d(real(rng), 0.0, real(rng)), Eigen::Vector3d(0.3, 0, 1)};
    EXPECT_FALSE(TryClassify(GlcFromWorld(rays, Eigen::Vector3d::UnitZ())).has_value());
  }
  Glc glc;
  glc.rays[0] << std::nan(""), 0, 0, 0;
  EXPECT_FALSE(TryClassify(glc).has_value());
}

}  // namespace
}  // namespace rayspace::glc

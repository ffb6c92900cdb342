// Table 2, checked constructively. Two GLCs sharing an edge share two rays r1, r2;
// in the direction field view (s-u, t-v) = M (u,v) + b with r1 at uv (0,0) and r2
// at uv e = (1,0), the shared rays fix M e = g (their slope difference) and the
// third ray at uv f = (0,1) picks M f = h freely. So M = [g h], and:
//   parallel rays     (g = 0):          orthographic, pushbroom, twisted (and EPI)
//   intersecting rays (g = (1,0) || e): pinhole, pushbroom, xslit, pencil (and EPI)
//   skew rays         (g = (0,1)):      pushbroom, xslit, pencil, twisted, bilinear
// The test builds every listed GLC (existence) and checks on random GLCs of every
// type which relations their ray pairs have (necessity: e.g. every two rays of a
// pinhole meet, of a bilinear camera are skew). Two types may share an edge iff a
// relation admits both as two different GLCs; this must reproduce the table.
#include "glc/adjacency.h"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>
#include <vector>

#include "tests/glc/glc_cases.h"
#include "tests/glc/glc_test_util.h"

namespace rayspace::glc {
namespace {

using testing::RandomGlc;

const Eigen::Vector2d kSlope1(0.2, -0.1);  // slope of r1

Eigen::Vector4d RayFrom(const Eigen::Vector2d& uv, const Eigen::Vector2d& slope) {
  Eigen::Vector4d r;
  r << uv + slope, uv;
  return r;
}

// The shared rays of each relation.
Eigen::Vector2d SharedSlopeDifference(RayPairRelation relation) {
  switch (relation) {
    case RayPairRelation::kParallel:
      return {0, 0};
    case RayPairRelation::kIntersecting:
      return {1, 0};
    default:
      return {0, 1};
  }
}

// The third ray making a GLC of `type` with the shared rays of `relation`, with a
// variant k = 1, 2 (different GLCs where the type allows it); none if this
// relation admits no such GLC.
std::optional<Glc> Build(RayPairRelation relation, GlcType type, int k) {
  const Eigen::Vector2d e(1, 0), f(0, 1);
  const Eigen::Vector2d g = SharedSlopeDifference(relation);
  Glc glc;
  glc.rays[0] = RayFrom({0, 0}, kSlope1);
  glc.rays[1] = RayFrom(e, kSlope1 + g);
  if (type == GlcType::kEpi) {
    if (relation == RayPairRelation::kSkew) return std::nullopt;
    // A third line in the plane of r1 and r2 (spanned by (e,0) and (slope1,1)).
    glc.rays[2] = RayFrom(0.5 * e, kSlope1 + 0.3 * k * e);
    return glc;
  }
  std::optional<Eigen::Vector2d> h;
  const double kk = k;
  switch (relation) {
    case RayPairRelation::kParallel:
      if (type == GlcType::kOrthographic) h = Eigen::Vector2d(0, 0);
      if (type == GlcType::kPushbroom) h = Eigen::Vector2d(0, kk);
      if (type == GlcType::kTwistedOrthographic) h = Eigen::Vector2d(kk, 0);
      break;
    case RayPairRelation::kIntersecting:  // M = [[1, h_e], [0, h_f]]
      if (type == GlcType::kPinhole) h = Eigen::Vector2d(0, 1);
      if (type == GlcType::kPushbroom) h = Eigen::Vector2d(kk - 1, 0);
      if (type == GlcType::kXslit) h = Eigen::Vector2d(0, 1 + kk);
      if (type == GlcType::kPencil) h = Eigen::Vector2d(kk, 1);
      break;
    default:  // skew: M = [[0, h_e], [1, h_f]], tr = h_f, det = -h_e
      if (type == GlcType::kPushbroom) h = Eigen::Vector2d(0, kk);
      if (type == GlcType::kXslit) h = Eigen::Vector2d(kk, 0);
      if (type == GlcType::kPencil) h = Eigen::Vector2d(-kk * kk, 2 * kk);
      if (type == GlcType::kTwistedOrthographic) h = Eigen::Vector2d(0, 0);
      if (type == GlcType::kBilinear) h = Eigen::Vector2d(-kk, 0);
      break;
  }
  if (!h) return std::nullopt;
  glc.rays[2] = RayFrom(f, kSlope1 + *h);
  return glc;
}

// True if ray r lies in the GLC (its 4D point is an affine combination).
bool Contains(const Glc& glc, const Eigen::Vector4d& r) {
  Eigen::Matrix<double, 4, 3> m;
  m << glc.rays[0] - glc.rays[2], glc.rays[1] - glc.rays[2], r - glc.rays[2];
  Eigen::JacobiSVD<Eigen::Matrix<double, 4, 3>> svd(m);
  return svd.singularValues()(2) < 1e-12 * svd.singularValues()(0);
}

const RayPairRelation kRelations[] = {RayPairRelation::kParallel, RayPairRelation::kIntersecting,
                                      RayPairRelation::kSkew};

TEST(AdjacencyTest, TableIsSymmetricAndMatchesThePaper) {
  for (GlcType a : kAllGlcTypes) {
    for (GlcType b : kAllGlcTypes) EXPECT_EQ(MayShareEdge(a, b), MayShareEdge(b, a));
  }
  // Spot checks against the printed table (paper, Table 2).
  EXPECT_FALSE(MayShareEdge(GlcType::kPinhole, GlcType::kPinhole));
  EXPECT_FALSE(MayShareEdge(GlcType::kPinhole, GlcType::kBilinear));
  EXPECT_TRUE(MayShareEdge(GlcType::kPinhole, GlcType::kXslit));
  EXPECT_FALSE(MayShareEdge(GlcType::kOrthographic, GlcType::kXslit));
  EXPECT_TRUE(MayShareEdge(GlcType::kOrthographic, GlcType::kTwistedOrthographic));
  EXPECT_TRUE(MayShareEdge(GlcType::kPushbroom, GlcType::kBilinear));
}

TEST(AdjacencyTest, ConstructedGlcsHaveTheClaimedTypeAndShareTheEdge) {
  for (RayPairRelation relation : kRelations) {
    for (GlcType type : kAllGlcTypes) {
      for (int k = 1; k <= 2; ++k) {
        const std::optional<Glc> glc = Build(relation, type, k);
        if (!glc) continue;
        EXPECT_EQ(Classify(*glc).type, type)
            << ToString(type) << " relation " << static_cast<int>(relation);
        EXPECT_EQ(Relation(glc->rays[0], glc->rays[1]), relation);
      }
    }
  }
}

TEST(AdjacencyTest, RayPairsOfEachTypeOnlyHaveTheAdmittedRelations) {
  // Necessity: a type only occurs with the relations the argument allows.
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::map<GlcType, std::set<RayPairRelation>> admitted;
  for (RayPairRelation relation : kRelations) {
    for (GlcType type : kAllGlcTypes) {
      if (Build(relation, type, 1)) admitted[type].insert(relation);
    }
  }
  for (GlcType type : kAllGlcTypes) {
    for (int trial = 0; trial < 40; ++trial) {
      const Glc glc = RandomGlc(type, rng, trial % 2 == 0);
      for (int pair = 0; pair < 10; ++pair) {
        const Eigen::Vector4d r1 = RayAt(glc, unit(rng), unit(rng));
        const Eigen::Vector4d r2 = RayAt(glc, unit(rng), unit(rng));
        const RayPairRelation relation = Relation(r1, r2);
        EXPECT_TRUE(admitted[type].count(relation))
            << ToString(type) << " has a pair with relation " << static_cast<int>(relation);
      }
    }
  }
  // And the rays of the degenerate types relate as their geometry says.
  EXPECT_EQ(admitted[GlcType::kPinhole], std::set{RayPairRelation::kIntersecting});
  EXPECT_EQ(admitted[GlcType::kOrthographic], std::set{RayPairRelation::kParallel});
  EXPECT_EQ(admitted[GlcType::kBilinear], std::set{RayPairRelation::kSkew});
}

TEST(AdjacencyTest, TableFollowsFromTheConstruction) {
  for (GlcType a : kAllGlcTypes) {
    for (GlcType b : kAllGlcTypes) {
      bool shareable = false;
      for (RayPairRelation relation : kRelations) {
        for (int ka = 1; ka <= 2 && !shareable; ++ka) {
          for (int kb = 1; kb <= 2 && !shareable; ++kb) {
            const std::optional<Glc> ga = Build(relation, a, ka);
            const std::optional<Glc> gb = Build(relation, b, kb);
            // Two different GLCs through the same two rays.
            if (ga && gb && !Contains(*ga, gb->rays[2])) shareable = true;
          }
        }
      }
      EXPECT_EQ(MayShareEdge(a, b), shareable) << ToString(a) << " / " << ToString(b);
    }
  }
}

}  // namespace
}  // namespace rayspace::glc

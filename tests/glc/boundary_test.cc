// Behaviour near every boundary of Table 1. Each test perturbs an exactly
// degenerate direction field M ((s-u, t-v) = M (u,v) + b) by eps and records what
// the tolerance (kClassifyTolerance = 1e-9, in normalised units) decides:
//   eps = 1e-12: still the degenerate type, and the deciding margin is < 1e-2;
//   eps = 1e-6:  the generic neighbour, and the deciding margin is > 10;
// and the decision value grows like eps (the margin measures it). Exception: the
// twisted orthographic point is a double zero eigenvalue of a defective M, whose
// eigenvalues move as sqrt(perturbation); the discriminant and the double root's
// square grow like eps^2 there, so the neighbour is seen from eps ~ sqrt(1e-9)
// (tested with eps = 1e-3).
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>

#include "glc/classify.h"
#include "tests/glc/glc_cases.h"
#include "tests/glc/glc_test_util.h"

namespace rayspace::glc {
namespace {

using testing::GlcFromField;

constexpr double kInside = 1e-12;
constexpr double kOutside = 1e-6;

Classification ClassifyField(const Eigen::Matrix2d& m) {
  return Classify(
      GlcFromField(m, Eigen::Vector2d(0.5, -0.25),
                   {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0.2), Eigen::Vector2d(-0.1, 1)}));
}

using Field = Eigen::Matrix2d (*)(double eps);
using Picker = const Decision& (*)(const Classification&);

void CheckBoundary(Field field, Picker decision, GlcType inside, GlcType outside,
                   double outside_eps = kOutside, int power = 1) {
  const Classification near = ClassifyField(field(kInside));
  EXPECT_EQ(near.type, inside) << ToString(near.type);
  EXPECT_LT(decision(near).Margin(), 1e-2);
  const Classification far = ClassifyField(field(outside_eps));
  EXPECT_EQ(far.type, outside) << ToString(far.type);
  EXPECT_GT(decision(far).Margin(), 10.0);
  // The decision value grows like eps^power.
  const Classification nearer = ClassifyField(field(0.1 * outside_eps));
  const double ratio = std::abs(decision(far).value / decision(nearer).value);
  const double expected = std::pow(10.0, power);
  EXPECT_GT(ratio, expected / 3.0);
  EXPECT_LT(ratio, expected * 3.0);
}

Eigen::Matrix2d Make(double a, double b, double c, double d) {
  Eigen::Matrix2d m;
  m << a, b, c, d;
  return m;
}

TEST(BoundaryTest, PinholeToPencil) {
  // M = I + eps E12: the rays miss a common point by eps -> two slits merge.
  CheckBoundary([](double e) { return Make(1, e, 0, 1); },
                [](const Classification& c) -> const Decision& { return c.waist; },
                GlcType::kPinhole, GlcType::kPencil);
}

TEST(BoundaryTest, PinholeToXslit) {
  CheckBoundary([](double e) { return Make(1 + e, 0, 0, 1); },
                [](const Classification& c) -> const Decision& { return c.waist; },
                GlcType::kPinhole, GlcType::kXslit);
}

TEST(BoundaryTest, OrthographicToPinhole) {
  // M = eps I: all directions equal up to eps (a centre 1/eps away).
  CheckBoundary([](double e) { return Make(e, 0, 0, e); },
                [](const Classification& c) -> const Decision& { return c.direction_spread; },
                GlcType::kOrthographic, GlcType::kPinhole);
}

TEST(BoundaryTest, OrthographicToTwisted) {
  CheckBoundary([](double e) { return Make(0, e, 0, 0); },
                [](const Classification& c) -> const Decision& { return c.direction_spread; },
                GlcType::kOrthographic, GlcType::kTwistedOrthographic);
}

TEST(BoundaryTest, PushbroomToXslit) {
  // A = det M -> 0: the second slit moves to infinity (depth -1/eps).
  CheckBoundary([](double e) { return Make(e, 0, 0, 1); },
                [](const Classification& c) -> const Decision& { return c.zero_root; },
                GlcType::kPushbroom, GlcType::kXslit);
}

TEST(BoundaryTest, PencilToXslit) {
  // Discriminant -> 0 from above: eigenvalues 1 +- sqrt(eps).
  CheckBoundary([](double e) { return Make(1, 1, e, 1); },
                [](const Classification& c) -> const Decision& { return c.double_root; },
                GlcType::kPencil, GlcType::kXslit);
}

TEST(BoundaryTest, PencilToBilinear) {
  // Discriminant -> 0 from below: eigenvalues 1 +- i sqrt(eps).
  CheckBoundary([](double e) { return Make(1, 1, -e, 1); },
                [](const Classification& c) -> const Decision& { return c.double_root; },
                GlcType::kPencil, GlcType::kBilinear);
}

TEST(BoundaryTest, TwistedToPushbroom) {
  // Nilpotent M plus eps on the diagonal: eigenvalues 0 and eps.
  CheckBoundary([](double e) { return Make(e, 1, 0, 0); },
                [](const Classification& c) -> const Decision& { return c.double_root; },
                GlcType::kTwistedOrthographic, GlcType::kPushbroom, 1e-3, 2);
}

TEST(BoundaryTest, TwistedToPencil) {
  // Double eigenvalue eps: A = eps^2, B = 2 eps -> 0.
  CheckBoundary([](double e) { return Make(e, 1, 0, e); },
                [](const Classification& c) -> const Decision& { return c.zero_root; },
                GlcType::kTwistedOrthographic, GlcType::kPencil, 1e-3, 2);
}

TEST(BoundaryTest, TwistedToBilinear) {
  CheckBoundary([](double e) { return Make(0, 1, -e, 0); },
                [](const Classification& c) -> const Decision& { return c.double_root; },
                GlcType::kTwistedOrthographic, GlcType::kBilinear);
}

TEST(BoundaryTest, TwistedToXslit) {
  CheckBoundary([](double e) { return Make(0, 1, e, 0); },
                [](const Classification& c) -> const Decision& { return c.double_root; },
                GlcType::kTwistedOrthographic, GlcType::kXslit);
}

TEST(BoundaryTest, EpiToNeighbour) {
  // Three lines in the plane y = 0, one lifted out of it by eps at the st plane.
  auto make = [](double e) {
    Glc glc;
    glc.rays[0] << 1.0, 0.0, 0.0, 0.0;
    glc.rays[1] << -0.5, 0.0, 1.0, 0.0;
    glc.rays[2] << 2.0, e, 0.5, 0.0;
    return Classify(glc);
  };
  const Classification near = make(kInside);
  EXPECT_EQ(near.type, GlcType::kEpi);
  EXPECT_LT(near.singular_pencil.Margin(), 1e-2);
  const Classification far = make(kOutside);
  EXPECT_NE(far.type, GlcType::kEpi);
  EXPECT_GT(far.singular_pencil.Margin(), 1e2);
}

TEST(BoundaryTest, ExactBoundaryValuesAreDecidedZero) {
  // On the boundary itself every deciding value is exactly representable zero.
  EXPECT_EQ(ClassifyField(Make(1, 0, 0, 1)).waist.Margin(), 0.0);
  EXPECT_EQ(ClassifyField(Make(0, 0, 0, 1)).type, GlcType::kPushbroom);
  EXPECT_EQ(ClassifyField(Make(0, 1, 0, 0)).type, GlcType::kTwistedOrthographic);
  EXPECT_EQ(ClassifyField(Make(0, 0, 0, 0)).direction_spread.Margin(), 0.0);
}

// ClassificationMargin: near 1 exactly where a sweep across a boundary changes type.
TEST(BoundaryTest, ClassificationMarginIsSmallOnlyAtTheBoundary) {
  const std::pair<Field, const char*> sweeps[] = {
      {[](double e) { return Make(1 + e, 0, 0, 1); }, "waist"},         // pinhole -> xslit
      {[](double e) { return Make(1, e, 0, 1); }, "waist"},             // pinhole -> pencil
      {[](double e) { return Make(e, 0, 0, e); }, "direction_spread"},  // orthographic -> pinhole
  };
  for (const auto& [field, boundary] : sweeps) {
    double previous_margin = 0;
    std::optional<GlcType> previous_type;
    int changes = 0;
    for (double k = -14; k <= -5; k += 0.25) {
      const Classification c = ClassifyField(field(std::pow(10.0, k)));
      const TypeMargin m = ClassificationMargin(c);
      ASSERT_GE(m.margin, 1.0);
      if (k == -14) {
        EXPECT_GT(m.margin, 1e3) << boundary;  // far inside the degenerate type
      }
      if (previous_type && *previous_type != c.type) {
        // A step of 10^0.25 crossed the threshold: both sides within that of it.
        ++changes;
        EXPECT_LT(m.margin, 2.0) << boundary << " at 1e" << k;
        EXPECT_LT(previous_margin, 2.0) << boundary << " at 1e" << k;
        EXPECT_EQ(m.decision, boundary);
      }
      previous_type = c.type;
      previous_margin = m.margin;
    }
    EXPECT_EQ(changes, 1) << boundary;
  }
}

TEST(BoundaryTest, GenericGlcsHaveLargeMargins) {
  std::mt19937_64 rng(31);
  for (GlcType type : kAllGlcTypes) {
    for (int trial = 0; trial < 50; ++trial) {
      const TypeMargin m = ClassificationMargin(Classify(testing::RandomGlc(type, rng, true)));
      EXPECT_GT(m.margin, 1e3) << ToString(type) << " " << m.decision;
      EXPECT_FALSE(m.decision.empty());
    }
  }
}

}  // namespace
}  // namespace rayspace::glc

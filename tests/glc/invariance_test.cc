// Exactly degenerate (integer) configurations keep their type under rigid motions
// (planes included), scalings 1e-6..1e6, generator permutations and plane shifts.
#include <gtest/gtest.h>

#include <random>

#include "glc/classify.h"
#include "tests/glc/glc_cases.h"
#include "tests/glc/glc_test_util.h"

namespace rayspace::glc {
namespace {

using testing::Permuted;
using testing::PlanesShifted;
using testing::RandomGlc;
using testing::RandomSimilarity;
using testing::Transformed;

// Decisions that came out "zero" on exact integer input must stay well inside the
// tolerance after the transformations: their margin (|value| / tolerance) stays
// below this. Rounding in a rigid motion is ~1e-15 relative, the tolerance 1e-9.
constexpr double kExactMargin = 1e-3;

std::string Describe(const Classification& c) {
  std::ostringstream out;
  out << ToString(c.type) << " spread " << c.direction_spread.Margin() << " waist "
      << c.waist.Margin() << " epi " << c.singular_pencil.Margin() << " edge "
      << c.edge_parallel.Margin() << " double " << c.double_root.Margin() << " zero "
      << c.zero_root.Margin();
  return out.str();
}

// The zero decisions of a degenerate type are small; the non-zero ones large.
void ExpectClearDecisions(const Classification& c) {
  for (const Decision* d : {&c.direction_spread, &c.waist, &c.singular_pencil, &c.edge_parallel,
                            &c.double_root, &c.zero_root}) {
    if (d->tolerance == 0) continue;  // not reached
    EXPECT_TRUE(d->Margin() < kExactMargin || d->Margin() > 1e3) << Describe(c);
  }
}

TEST(InvarianceTest, IntegerDegenerateConfigurationsUnderSimilarities) {
  std::mt19937_64 rng(1234);
  const double scales[] = {1e-6, 1e-3, 1.0, 1e3, 1e6};
  for (GlcType type : kAllGlcTypes) {
    for (int trial = 0; trial < 25; ++trial) {
      const Glc exact = RandomGlc(type, rng, /*integer=*/true);
      const Classification base = Classify(exact);
      ASSERT_EQ(base.type, type) << trial << " " << Describe(base);
      ExpectClearDecisions(base);
      for (double scale : scales) {
        const Glc moved = Transformed(exact, RandomSimilarity(rng, scale));
        const Classification c = Classify(moved);
        ASSERT_EQ(c.type, type) << "scale " << scale << " trial " << trial << " " << Describe(c);
        ExpectClearDecisions(c);
      }
    }
  }
}

TEST(InvarianceTest, PermutationsAndPlaneShifts) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> shift(-5.0, 5.0);
  std::uniform_real_distribution<double> log_spacing(-3.0, 3.0);
  const int permutations[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (GlcType type : kAllGlcTypes) {
    for (int trial = 0; trial < 20; ++trial) {
      const Glc glc = RandomGlc(type, rng, trial % 2 == 0);
      for (const auto& p : permutations) {
        const Classification c = Classify(Permuted(glc, p[0], p[1], p[2]));
        ASSERT_EQ(c.type, type) << Describe(c);
      }
      // Same lines, planes moved along the normal and re-spaced (the planes' world
      // positions scale with the spacing so the shift stays comparable).
      const double spacing = std::pow(10.0, log_spacing(rng));
      const Glc shifted = PlanesShifted(glc, shift(rng) * spacing, spacing);
      const Classification c = Classify(shifted);
      ASSERT_EQ(c.type, type) << "shifted: " << Describe(c);
      // The singular geometry is the same in world coordinates.
      const Classification before = Classify(glc);
      if (before.center) {
        EXPECT_LT((*before.center - *c.center).norm(), 1e-8 * spacing + 1e-8);
      }
      ASSERT_EQ(before.slits.size(), c.slits.size());
    }
  }
}

TEST(InvarianceTest, CoordinatesFarFromTheOrigin) {
  // A unit-size configuration 1e4 away from the world origin: rounding of the
  // coordinates (1e-12) is still far below the tolerance.
  std::mt19937_64 rng(5);
  for (GlcType type : kAllGlcTypes) {
    for (int trial = 0; trial < 10; ++trial) {
      testing::Similarity far = RandomSimilarity(rng, 1.0);
      far.translation *= 1e3;
      const Classification c = Classify(Transformed(RandomGlc(type, rng, true), far));
      ASSERT_EQ(c.type, type) << Describe(c);
    }
  }
}

}  // namespace
}  // namespace rayspace::glc

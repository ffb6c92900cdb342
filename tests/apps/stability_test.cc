// Numerical stability at the extremes through the whole render path (sequence
// file -> layout generator -> ray mesh and Table 2 check -> tiler -> light field):
// one flight over analytic ground, scaled from micrometres to megametres and moved
// far from the origin, renders the same image with the same accuracy.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "apps/layout_generators.h"
#include "flight_fixture.h"
#include "io/image_io.h"
#include "mosaic/io/layout_json.h"

namespace rayspace::apps {
namespace {

using namespace testing;

struct Placement {
  std::string name;
  double scale;
  Eigen::Vector3d offset;
};

// The layout `panorama` makes for the flight, rendered; the image and its
// measurement against the analytic ground.
struct Rendered {
  Measured measured;
  cv::Mat rgba;
  nlohmann::json summary;
};

Rendered RenderFlight(const Placement& placement, Transition transition) {
  World world = ZUp();
  world.scale = placement.scale;
  world.offset = placement.offset;
  const fs::path dir = TempDir("stability_" + placement.name);
  const fs::path views = WriteFlight(dir, world, {0, 4, 8, 12, 16, 20, 24, 28, 32});
  PanoramaOptions options;
  options.transition = transition;
  options.cell_px = 8;
  const GeneratedLayout generated = MakePanoramaLayout(views, options);
  mosaic::SaveLayout(generated.layout, dir / "layout.json");
  Rendered r;
  r.measured = RenderAndMeasure(dir, world, dir / "layout.json");
  r.rgba = io::ReadImage(dir / "out.png", io::PixelType::kFloat);
  r.summary = generated.summary;
  fs::remove_all(dir);
  return r;
}

double MaxDifference(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return 1e9;
  return cv::norm(a, b, cv::NORM_INF);
}

TEST(Stability, SceneScaleAndPositionDoNotChangeTheRender) {
  const std::vector<Placement> placements = {
      {"micrometres", 1e-6, Eigen::Vector3d::Zero()},
      {"millimetres", 1e-3, Eigen::Vector3d::Zero()},
      {"kilometres", 1e3, Eigen::Vector3d::Zero()},
      {"megametres", 1e6, Eigen::Vector3d::Zero()},
      // 2000 km from the origin along the ground (which then still passes through
      // the origin: with cameras only, the dominant plane is guessed through it).
      {"far_from_origin", 1, Eigen::Vector3d(1e6, -2e6, 0)},
      {"kilometres_far_from_origin", 1e3, Eigen::Vector3d(-3e8, 1e8, 0)},
  };
  for (const Transition transition : {Transition::kBlend, Transition::kXslit}) {
    SCOPED_TRACE(transition == Transition::kBlend ? "blend" : "xslit");
    const Rendered reference = RenderFlight({"metres", 1, Eigen::Vector3d::Zero()}, transition);
    ASSERT_GE(reference.measured.covered, 0.999);
    ASSERT_GE(reference.measured.psnr_db, 45);
    std::printf(
        "stability: %s metres scale=1 offset_m=0 psnr_db=%.2f covered=%.4f "
        "max_difference_levels=0\n",
        transition == Transition::kBlend ? "blend" : "xslit", reference.measured.psnr_db,
        reference.measured.covered);
    for (const Placement& placement : placements) {
      SCOPED_TRACE(placement.name);
      const Rendered r = RenderFlight(placement, transition);
      EXPECT_GE(r.measured.covered, 0.999);
      EXPECT_EQ(r.measured.wrong_rays, 0);
      EXPECT_GE(r.measured.psnr_db, 45);
      EXPECT_TRUE(r.measured.result.tiling.violations.empty());
      ASSERT_EQ(r.summary["keys"].size(), reference.summary["keys"].size());
      for (size_t k = 0; k < r.summary["keys"].size(); ++k) {
        EXPECT_EQ(r.summary["keys"][k]["view"], reference.summary["keys"][k]["view"]);
      }
      // The same image, up to rounding: at most one 8-bit level anywhere.
      const double difference = MaxDifference(r.rgba, reference.rgba);
      EXPECT_LE(difference, 1.0 / 255 + 1e-6);
      // One line per case for scripts/stability.sh (docs/stability.md's table).
      std::printf(
          "stability: %s %s scale=%g offset_m=%.3g psnr_db=%.2f covered=%.4f "
          "max_difference_levels=%.0f\n",
          transition == Transition::kBlend ? "blend" : "xslit", placement.name.c_str(),
          placement.scale, placement.offset.norm(), r.measured.psnr_db, r.measured.covered,
          std::round(255 * difference));
    }
  }
}

// Views nearly on top of each other (a micrometre apart, 40 m up) hold no
// panorama: the generator says so in one line instead of dividing by the gap.
TEST(Stability, NearlyCoincidentViewsAreRefusedWithAReason) {
  const fs::path dir = TempDir("stability_coincident");
  const fs::path views = WriteFlight(dir, ZUp(), {0, 1e-6, 2e-6, 3e-6});
  ExpectError([&] { MakePanoramaLayout(views, {}); }, "do not move along the dominant plane");
  StripOptions strip;
  ExpectError([&] { MakeStripLayout(views, strip); }, views.string());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::apps

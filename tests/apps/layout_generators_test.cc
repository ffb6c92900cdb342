// Layout generators (apps/layout_generators.h) on flights over flat analytic
// ground (z-up and y-up, flying either way): coverage, Table 2, accuracy of the
// render against the exact colour of every pixel's ray; bad sequences.
#include "apps/layout_generators.h"

#include <gtest/gtest.h>

#include "base/error.h"
#include "flight_fixture.h"
#include "mosaic/io/layout_json.h"
#include "tests/pinhole_camera.h"

namespace rayspace::apps {
namespace {

using namespace testing;

std::vector<double> Track(int count, double step, double start = 0) {
  std::vector<double> xs;
  for (int i = 0; i < count; ++i) xs.push_back(start + i * step);
  return xs;
}

struct Case {
  std::string name;
  World world;
  std::vector<double> xs;
  Transition transition;
  bool along_image_y = false;   // the flight runs down the images (strips span their width)
  double principal_offset = 0;  // pixels from the image's middle (synth: 0.5)
};

TEST(PanoramaLayout, CoversAndMatchesTheGroundForEveryTransition) {
  const std::vector<Case> cases = {
      {"blend_zup", ZUp(), Track(9, 4), Transition::kBlend},
      {"blend_yup_backwards", YUp(), Track(9, -4, 16), Transition::kBlend},
      {"pushbroom", ZUp(), Track(9, 4), Transition::kPushbroom},
      {"xslit", YUp(), Track(9, 4), Transition::kXslit},
      {"pushbroom_down_the_images", ZUp(), Track(9, 4), Transition::kPushbroom, true},
      // The strips' middle rows look through the principal point: off the image's
      // middle, they must still reach the keys' first and last rows.
      {"pushbroom_principal_half_off", ZUp(), Track(9, 4), Transition::kPushbroom, false, 0.5},
      {"xslit_principal_off", YUp(), Track(9, 4), Transition::kXslit, true, -2.5}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path dir = TempDir("panorama_" + c.name);
    const fs::path views = WriteFlight(dir, c.world, c.xs, c.along_image_y, c.principal_offset);
    PanoramaOptions options;
    options.transition = c.transition;
    options.cell_px = 8;
    const GeneratedLayout generated = MakePanoramaLayout(views, options);
    EXPECT_GE(generated.summary["keys"].size(), 3u);
    // Every strip spans the output's rows: its crop, placed, reaches the top and
    // bottom edges (else the mesh vertices there fall outside it, and the last
    // cell row under the strip is a hole where the keys do not reach).
    for (const mosaic::FragmentSpec& fragment : generated.layout.fragments) {
      if (fragment.kind != mosaic::FragmentKind::kPushbroom &&
          fragment.kind != mosaic::FragmentKind::kXslit) {
        continue;
      }
      double top = 1e9, bottom = -1e9;
      for (const Eigen::Vector2d& p : fragment.crop) {
        const double y = (fragment.output_from_fragment * p).y();
        top = std::min(top, y);
        bottom = std::max(bottom, y);
      }
      EXPECT_LE(top, -0.5 + 1e-6) << fragment.name;
      EXPECT_GE(bottom, generated.layout.height - 0.5 - 1e-6) << fragment.name;
    }
    mosaic::SaveLayout(generated.layout, dir / "layout.json");
    const Measured m = RenderAndMeasure(dir, c.world, dir / "layout.json");
    EXPECT_GE(m.covered, 0.999);
    EXPECT_EQ(m.wrong_rays, 0);
    EXPECT_GE(m.psnr_db, 45);
    EXPECT_TRUE(m.result.tiling.violations.empty());
    // Key regions are whole-pixel copies of their views.
    EXPECT_GT(m.result.panorama.copy_pixels, 0);
    fs::remove_all(dir);
  }
}

TEST(PanoramaLayout, KeyViewsEveryKViewsOrMetresAndTargetHeight) {
  const fs::path dir = TempDir("panorama_keys");
  const fs::path views = WriteFlight(dir, ZUp(), Track(9, 4));
  PanoramaOptions options;
  options.every_views = 4;
  EXPECT_EQ(MakePanoramaLayout(views, options).summary["keys"].size(), 3u);
  options.every_views = 0;
  options.every_m = 8;
  EXPECT_EQ(MakePanoramaLayout(views, options).summary["keys"].size(), 5u);
  options.height = 36;
  EXPECT_EQ(MakePanoramaLayout(views, options).layout.height, 36);
  fs::remove_all(dir);
}

TEST(StripLayout, PushbroomOverTheWholeFlight) {
  const fs::path dir = TempDir("strip");
  const fs::path views = WriteFlight(dir, YUp(), Track(7, 4));
  StripOptions options;
  options.cell_px = 8;
  const GeneratedLayout generated = MakeStripLayout(views, options);
  EXPECT_EQ(generated.layout.fragments.size(), 1u);
  mosaic::SaveLayout(generated.layout, dir / "layout.json");
  const Measured m = RenderAndMeasure(dir, YUp(), dir / "layout.json");
  EXPECT_GE(m.covered, 0.99);
  EXPECT_GE(m.psnr_db, 40);
  EXPECT_TRUE(m.result.tiling.violations.empty());
  fs::remove_all(dir);
}

TEST(PanoramaLayout, BadSequences) {
  const fs::path dir = TempDir("panorama_bad");
  const fs::path one = WriteFlight(dir / "one", ZUp(), {0});
  ExpectError([&] { MakePanoramaLayout(one, {}); }, "at least 2 views");
  // Views 60 m apart: 96 px at 60 px focal from 40 m see 64 m; no shared centre.
  const fs::path apart = WriteFlight(dir / "apart", ZUp(), {0, 60, 120});
  ExpectError([&] { MakePanoramaLayout(apart, {}); }, "do not overlap");
  PanoramaOptions far;
  far.every_m = 500;
  ExpectError([&] { MakePanoramaLayout(WriteFlight(dir / "ok", ZUp(), Track(5, 4)), far); },
              "only one key view");
  // A turntable: views all around a centre.
  calib::Sequence turntable;
  turntable.kind = calib::SequenceKind::kTurntable;
  turntable.turntable = calib::Turntable{};  // centre 0, axis z
  for (int i = 0; i < 8; ++i) {
    calib::View view;
    view.id = std::to_string(i);
    const double a = i * 3.14159265358979 / 4;
    const Eigen::Vector3d c(4 * std::cos(a), 4 * std::sin(a), 1);
    view.camera =
        test_support::PinholeCamera(32, 32, 30, calib::LookAt(c, -c, Eigen::Vector3d::UnitZ()));
    view.image = dir / "view.png";
    turntable.views.push_back(view);
  }
  io::WriteImage(dir / "view.png", cv::Mat(32, 32, CV_8UC3, cv::Scalar::all(128)),
                 io::PixelType::kUint8);
  calib::SaveSequence(turntable, dir / "turntable.json");
  ExpectError([&] { MakePanoramaLayout(dir / "turntable.json", {}); }, "turntable");
  StripOptions strip;
  ExpectError([&] { MakeStripLayout(dir / "turntable.json", strip); }, "turntable");
  ExpectError(
      [&] {
        PanoramaOptions bad;
        bad.transition_fraction = 1.5;
        MakePanoramaLayout(one, bad);
      },
      "--transition-width");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::apps

// Turntable layout generators (apps/layout_generators.h: omni, neocubist) on a
// small synthetic teapot turntable: coverage, Table 2, the azimuth the omni image
// spans, seams, accuracy of the render against the ray-traced truth of the same
// rays, whole-pixel copies; bad sequences and options.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <map>

#include <opencv2/core.hpp>

#include "apps/layout_generators.h"
#include "apps/render_job.h"
#include "base/error.h"
#include "calib/path.h"
#include "flight_fixture.h"
#include "io/image_io.h"
#include "mosaic/io/layout_json.h"
#include "mosaic/ray_mesh.h"
#include "scene/synth.h"

namespace rayspace::apps {
namespace {

using namespace testing;

// A teapot turntable of `frames` views of 192 x 144 (40 degree field of view),
// once per frame count and test binary.
fs::path Teapot(int frames) {
  static std::map<int, fs::path> made;
  if (made.count(frames)) return made[frames];
  const fs::path root = TempDir("teapot" + std::to_string(frames));
  scene::TurntableSynthOptions options;
  options.scene = "teapot";
  options.path.radius = 3.5;
  options.path.frame_count = frames;
  options.path.image.width = 192;
  options.path.image.height = 144;
  options.path.image.horizontal_fov_deg = 40;
  options.output.directory = root / "seq";
  options.output.supersampling = 2;
  options.output.quiet = true;
  scene::SynthesizeTurntable(options);
  return made[frames] = root / "seq" / "views.json";
}

struct Rendered {
  RenderJobResult result;
  double covered = 0;  // compared + unseen share of the pixels inside fragments
};

Rendered RenderWithTruth(const fs::path& dir, const GeneratedLayout& generated,
                         bool sampling_planes = false) {
  mosaic::SaveLayout(generated.layout, dir / "layout.json");
  RenderJob job;
  job.layout = dir / "layout.json";
  job.output = dir / "out.png";
  job.ground_truth = dir / "truth.png";
  job.fail_on_violations = true;
  job.sampling_planes = sampling_planes;
  job.quiet = true;
  Rendered r;
  r.result = RunRenderJob(job);
  const auto& stats = r.result.panorama;
  r.covered = 1.0 - static_cast<double>(stats.uncovered_pixels) / static_cast<double>(stats.pixels);
  return r;
}

// Cameras only (grey images), for the checks that fail before any pixel is read.
fs::path SaveCameras(calib::Sequence sequence, const fs::path& dir, const std::string& name) {
  const calib::Camera& camera = sequence.views.front().camera;
  const fs::path image = dir / (name + ".png");
  io::WriteImage(image, cv::Mat(camera.height, camera.width, CV_8UC3, cv::Scalar::all(128)),
                 io::PixelType::kUint8);
  for (calib::View& view : sequence.views) {
    view.image = image;
    view.depth.reset();
  }
  calib::SaveSequence(sequence, dir / (name + ".json"));
  return dir / (name + ".json");
}

// A straight flight of five cameras (grey images).
fs::path FlightCameras(const fs::path& dir) {
  calib::FlightPathOptions flight;
  flight.frame_count = 5;
  flight.image.width = 32;
  flight.image.height = 24;
  return SaveCameras(calib::MakeFlightPathSequence(flight, dir, false), dir, "flight");
}

TEST(OmniLayout, ThreeHundredSixtyDegreesOnceWithoutViolationsAndMatchesTheRayTracer) {
  const fs::path dir = TempDir("omni");
  OmniOptions options;
  const GeneratedLayout generated = MakeOmniLayout(Teapot(36), options);
  const mosaic::Layout& layout = generated.layout;
  EXPECT_EQ(layout.fragments.size(), 36u);
  EXPECT_EQ(layout.frames.size(), 35u);
  EXPECT_EQ(generated.summary["tiling"]["violations"], 0);
  // Every seam lies on a principal column between mirrored frames: exact.
  EXPECT_LT(generated.summary["tiling"]["seams"]["max_angle_deg"].get<double>(), 1e-9);
  // Each strip is a whole-pixel copy of its view.
  for (const auto& fragment : layout.fragments) {
    const Eigen::Vector2d t = fragment.output_from_fragment.translation();
    EXPECT_TRUE(fragment.output_from_fragment.linear().isIdentity(0));
    EXPECT_EQ(t, t.array().round().matrix());
  }
  // The view directions go once around the object.
  const double span = generated.summary["direction_azimuth_span_deg"].get<double>();
  EXPECT_GE(span, 330);
  EXPECT_LE(span, 370);

  const Rendered r = RenderWithTruth(dir, generated);
  EXPECT_TRUE(r.result.tiling.violations.empty());
  EXPECT_EQ(r.result.tiling.seams.edges,
            34 * ((layout.height + layout.cell_px - 1) / layout.cell_px));
  EXPECT_GE(r.covered, 0.999);
  EXPECT_GT(r.result.panorama.ray_pixels, 0);
  // The strips are the views' pixels; the one-cell joins are light-field lookups
  // of new rays, which blur the glyph texture. At these 192 x 144 views a join is
  // a third of each 6 px strip (measured 25.6 dB; 30.0 dB for 640 x 480 views,
  // docs/layout.md).
  ASSERT_TRUE(r.result.accuracy);
  ASSERT_TRUE(r.result.accuracy->all.psnr_db && r.result.accuracy->copied.psnr_db);
  EXPECT_GE(*r.result.accuracy->copied.psnr_db, 45);
  EXPECT_GE(*r.result.accuracy->all.psnr_db, 25);
  fs::remove_all(dir);
}

TEST(OmniLayout, BadSequencesAndOptions) {
  const fs::path dir = TempDir("omni_bad");
  // Too few views.
  calib::TurntableOptions two;
  two.frame_count = 2;
  two.image.width = 32;
  two.image.height = 24;
  const fs::path two_views = SaveCameras(calib::MakeTurntableSequence(two, dir, false), dir, "two");
  ExpectError([&] { MakeOmniLayout(two_views, {}); }, "at least 3 views");
  // A flight.
  const fs::path flight_views = FlightCameras(dir);
  ExpectError([&] { MakeOmniLayout(flight_views, {}); }, "a flight");
  // Views that do not overlap: four views 90 degrees apart see no common side
  // of a 1 m object.
  calib::TurntableOptions four;
  four.frame_count = 4;
  four.radius = 3.5;
  four.image.width = 64;
  four.image.height = 48;
  const fs::path four_views =
      SaveCameras(calib::MakeTurntableSequence(four, dir, false), dir, "four");
  OmniOptions wide;
  wide.radius = 1;
  ExpectError([&] { MakeOmniLayout(four_views, wide); }, "do not overlap");
  // No depth maps, no radius.
  ExpectError([&] { MakeOmniLayout(four_views, {}); }, "give --radius");
  OmniOptions bad;
  bad.transition_fraction = 1;
  ExpectError([&] { MakeOmniLayout(Teapot(36), bad); }, "--transition-width");
  bad = {};
  bad.start_view = "nope";
  ExpectError([&] { MakeOmniLayout(Teapot(36), bad); }, "--start: no view \"nope\"");
  bad = {};
  bad.cell_px = 64;
  ExpectError([&] { MakeOmniLayout(Teapot(36), bad); }, "less than one mesh cell");
  fs::remove_all(dir);
}

TEST(NeocubistLayout, RegionsOfOtherViewsWhereTheBaseSeesThemAsCopies) {
  const fs::path dir = TempDir("neocubist");
  NeocubistOptions options;
  options.base_view = "000009";
  options.regions = {ParseNeocubistRegion("spout=000005:40,45,95,95", "--region"),
                     ParseNeocubistRegion("handle=000013:110,45,160,95", "--region")};
  const GeneratedLayout generated = MakeNeocubistLayout(Teapot(36), options);
  const mosaic::Layout& layout = generated.layout;
  EXPECT_EQ(layout.width, 192);
  EXPECT_EQ(layout.height, 144);
  for (const auto& fragment : layout.fragments) {
    const Eigen::Vector2d t = fragment.output_from_fragment.translation();
    EXPECT_EQ(t, t.array().round().matrix()) << fragment.name;
  }
  EXPECT_EQ(layout.fragments.back().name, "handle");
  EXPECT_EQ(layout.fragments.back().view, "000013");
  const Rendered r = RenderWithTruth(dir, generated);
  EXPECT_TRUE(r.result.tiling.violations.empty());
  EXPECT_GE(r.covered, 0.999);
  // Away from the 16 px blend bands everything is a copy of a view (measured
  // 64% of these small images; the bands' light-field lookups 23.0 dB overall).
  EXPECT_GT(static_cast<double>(r.result.panorama.copy_pixels) /
                static_cast<double>(r.result.panorama.pixels),
            0.6);
  ASSERT_TRUE(r.result.accuracy && r.result.accuracy->all.psnr_db &&
              r.result.accuracy->copied.psnr_db);
  EXPECT_GE(*r.result.accuracy->copied.psnr_db, 45);
  EXPECT_GE(*r.result.accuracy->all.psnr_db, 22.5);
  fs::remove_all(dir);
}

TEST(NeocubistLayout, SamplingPlanesLeaveTheCopiesAlone) {
  // The copied regions show the views' own pixels; weights there would only make
  // the truth of the rays disagree with them (UniformOverCopies).
  const fs::path dir = TempDir("neocubist_sampling");
  NeocubistOptions options;
  options.base_view = "000009";
  options.regions = {ParseNeocubistRegion("spout=000005:40,45,95,95", "--region")};
  const GeneratedLayout generated = MakeNeocubistLayout(Teapot(36), options);
  const Rendered plain = RenderWithTruth(dir, generated);
  const Rendered planes = RenderWithTruth(dir, generated, /*sampling_planes=*/true);
  const nlohmann::json& s = planes.result.summary.at("sampling_planes");
  EXPECT_GT(s["uniform_vertices"].get<int>(), 0);
  ASSERT_FALSE(s["trials"].empty());
  EXPECT_TRUE(s["trials"][0]["usable"].get<bool>());
  // Applied only in the regions where they reduce the distortion.
  ASSERT_FALSE(s["regions"].empty());
  int applied = 0;
  for (const nlohmann::json& region : s["regions"]) {
    const double before = region["within_triangle_log_mean_before"].get<double>();
    const double after = region["within_triangle_log_mean_after"].get<double>();
    if (region["applied"].get<bool>()) {
      ++applied;
      EXPECT_LT(after, before) << region.dump();
    } else {
      EXPECT_EQ(after, before) << region.dump();
    }
  }
  EXPECT_EQ(s["applied_regions"].get<int>(), applied);
  EXPECT_EQ(s["applied"].get<bool>(), applied > 0);
  ASSERT_TRUE(planes.result.accuracy && planes.result.accuracy->copied.psnr_db);
  EXPECT_GE(*planes.result.accuracy->copied.psnr_db, 45);
  EXPECT_GE(*planes.result.accuracy->all.psnr_db, *plain.result.accuracy->all.psnr_db - 0.5);
  fs::remove_all(dir);
}

TEST(NeocubistLayout, SamplingPlanesFieldRendersAsTheFlag) {
  NeocubistOptions options;
  options.base_view = "000009";
  options.regions = {ParseNeocubistRegion("spout=000005:40,45,95,95", "--region")};
  GeneratedLayout generated = MakeNeocubistLayout(Teapot(36), options);
  const fs::path flag_dir = TempDir("sampling_flag"), field_dir = TempDir("sampling_field");
  const Rendered flag = RenderWithTruth(flag_dir, generated, /*sampling_planes=*/true);
  generated.layout.sampling_planes = true;
  const Rendered field = RenderWithTruth(field_dir, generated);
  ASSERT_TRUE(field.result.summary.contains("sampling_planes"));
  EXPECT_EQ(field.result.summary["sampling_planes"], flag.result.summary["sampling_planes"]);
  for (const char* file : {"out.png", "truth.png"}) {
    const cv::Mat a = io::ReadImage(flag_dir / file), b = io::ReadImage(field_dir / file);
    ASSERT_EQ(a.size(), b.size()) << file;
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0) << file;
  }
  fs::remove_all(flag_dir);
  fs::remove_all(field_dir);
}

TEST(NeocubistLayout, BadRegionsAndSequences) {
  ExpectError([] { ParseNeocubistRegion("000001:1,2,3", "--region"); }, "--region: expected");
  ExpectError([] { ParseNeocubistRegion("000001:5,2,3,9", "--region"); }, "X1 > X0");
  NeocubistOptions options;
  options.regions = {ParseNeocubistRegion("a=000005:10,40,80,110", "--region")};
  NeocubistOptions unknown = options;
  unknown.regions[0].view = "999";
  ExpectError([&] { MakeNeocubistLayout(Teapot(36), unknown); }, "--region a: no view \"999\"");
  NeocubistOptions outside = options;
  outside.regions[0] = ParseNeocubistRegion("a=000005:0,40,80,110", "--region");
  ExpectError([&] { MakeNeocubistLayout(Teapot(36), outside); }, "leaves view");
  NeocubistOptions overlapping = options;
  overlapping.regions.push_back(ParseNeocubistRegion("b=000005:20,50,90,120", "--region"));
  ExpectError([&] { MakeNeocubistLayout(Teapot(36), overlapping); }, "overlaps a");
  NeocubistOptions none;
  ExpectError([&] { MakeNeocubistLayout(Teapot(36), none); }, "at least one region");
  const fs::path dir = TempDir("neocubist_bad");
  const fs::path flight_views = FlightCameras(dir);
  ExpectError([&] { MakeNeocubistLayout(flight_views, options); }, "a flight");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::apps

// Synthetic sequences: output loads back through calib, depth maps agree with
// the ray tracer, the output directory policy, and the CLI's errors.
#include "scene/synth.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include "base/error.h"
#include "calib/sequence.h"
#include "io/image_io.h"
#include "scene/render_view.h"
#include "scene/scene.h"
#include "scene_test_util.h"
#include "tests/run_rayspace.h"

namespace rayspace::scene {
namespace {

FlightSynthOptions SmallFlight(const std::filesystem::path& dir) {
  FlightSynthOptions options;
  options.path.frame_count = 3;
  options.path.image.width = 48;
  options.path.image.height = 36;
  options.path.from = {-60, 0};
  options.path.to = {60, 0};
  options.output.directory = dir;
  options.output.supersampling = 2;
  options.output.quiet = true;
  return options;
}

TEST(SynthTest, FlightLoadsBackThroughCalibWithExactCamerasAndDepth) {
  testing::TempDir tmp;
  const auto dir = tmp.path() / "flight";
  const FlightSynthOptions options = SmallFlight(dir);
  const calib::Sequence written = SynthesizeFlight(options);
  const calib::Sequence loaded = calib::LoadSequence(dir / "views.json");
  EXPECT_EQ(loaded.kind, calib::SequenceKind::kFlightPath);
  ASSERT_EQ(loaded.views.size(), 3u);
  EXPECT_EQ(loaded.metadata.at("scene"), "city");
  EXPECT_EQ(loaded.metadata.at("seed"), 1);
  EXPECT_EQ(loaded.metadata.at("supersampling"), 2);
  const std::vector<calib::Camera> cameras = calib::GenerateFlightPath(options.path);
  const auto city = MakeBuiltinScene("city", 1);
  for (size_t i = 0; i < loaded.views.size(); ++i) {
    const calib::View& view = loaded.views[i];
    // Cameras exact (JSON round trip of doubles).
    EXPECT_TRUE(
        view.camera.world_from_cam.matrix().isApprox(cameras[i].world_from_cam.matrix(), 1e-12));
    EXPECT_DOUBLE_EQ(view.camera.intrinsics.fx, cameras[i].intrinsics.fx);
    ASSERT_TRUE(view.depth.has_value());
    const cv::Mat image = io::ReadImage(view.image, io::PixelType::kFloat);
    const cv::Mat depth = io::ReadImage(*view.depth, io::PixelType::kFloat);
    ASSERT_EQ(image.size(), cv::Size(48, 36));
    ASSERT_EQ(depth.type(), CV_32FC1);
    // The depth file is the float render, bit for bit.
    const ViewRender render = RenderView(*city, cameras[i], {2});
    EXPECT_EQ(cv::norm(depth, render.depth, cv::NORM_INF), 0.0);
    // And the colour is its 8-bit quantisation.
    EXPECT_LE(cv::norm(image, render.rgb, cv::NORM_INF), 0.5 / 255 + 1e-6);
    // Depth agrees with the ray tracer's hit through the pixel centre.
    const Eigen::Vector3d axis = calib::OpticalAxis(view.camera);
    for (const auto& [x, y] : {std::pair{0, 0}, std::pair{24, 18}, std::pair{47, 35}}) {
      const glc::Ray ray = calib::PixelToRay(view.camera, Eigen::Vector2d(x, y));
      const auto hit = city->Intersect(ray);
      ASSERT_TRUE(hit.has_value());
      EXPECT_NEAR(depth.at<float>(y, x), hit->t * ray.direction.dot(axis), 1e-4 * hit->t);
    }
  }
}

TEST(SynthTest, TurntableRecordsItsAxis) {
  testing::TempDir tmp;
  TurntableSynthOptions options;
  options.scene = "figure";
  options.path.radius = 3.5;
  options.path.frame_count = 4;
  options.path.image.width = 40;
  options.path.image.height = 30;
  options.path.image.horizontal_fov_deg = 40;
  options.output.directory = tmp.path() / "tt";
  options.output.supersampling = 1;
  options.output.quiet = true;
  SynthesizeTurntable(options);
  const calib::Sequence loaded = calib::LoadSequence(tmp.path() / "tt" / "views.json");
  EXPECT_EQ(loaded.kind, calib::SequenceKind::kTurntable);
  ASSERT_TRUE(loaded.turntable.has_value());
  EXPECT_TRUE(loaded.turntable->axis.isApprox(Eigen::Vector3d::UnitZ()));
  ASSERT_EQ(loaded.views.size(), 4u);
  // The object is in view: the centre pixel hits at about the radius.
  const cv::Mat depth = io::ReadImage(*loaded.views[0].depth, io::PixelType::kFloat);
  EXPECT_GT(depth.at<float>(15, 20), 2.5f);
  EXPECT_LT(depth.at<float>(15, 20), 4.0f);
}

TEST(SynthTest, RefusesNonEmptyDirectoryWithoutForceAndKeepsUserFiles) {
  testing::TempDir tmp;
  const auto dir = tmp.path() / "out";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "notes.txt") << "mine";
  FlightSynthOptions options = SmallFlight(dir);
  EXPECT_THROW(SynthesizeFlight(options), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "views.json"));
  EXPECT_FALSE(std::filesystem::exists(dir / "images"));
  options.output.force = true;
  SynthesizeFlight(options);
  EXPECT_TRUE(std::filesystem::exists(dir / "views.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "notes.txt"));
  // A file in place of the directory.
  options.output.directory = dir / "notes.txt";
  EXPECT_THROW(SynthesizeFlight(options), InputError);
}

TEST(SynthTest, BadOptionsWriteNothing) {
  testing::TempDir tmp;
  FlightSynthOptions options = SmallFlight(tmp.path() / "a");
  options.output.supersampling = 0;
  EXPECT_THROW(SynthesizeFlight(options), InputError);
  options = SmallFlight(tmp.path() / "b");
  options.scene = "no_such_scene";
  EXPECT_THROW(SynthesizeFlight(options), InputError);
  options = SmallFlight(tmp.path() / "c");
  options.scene = (tmp.path() / "missing.obj").string();
  EXPECT_THROW(SynthesizeFlight(options), InputError);
  options = SmallFlight(tmp.path() / "d");
  options.path.image.width = -5;
  EXPECT_THROW(SynthesizeFlight(options), InputError);
  for (const char* name : {"a", "b", "c", "d"}) {
    EXPECT_FALSE(std::filesystem::exists(tmp.path() / name)) << name;
  }
}

// The CLI end to end: exit code 2 and a one-line error naming the file.
int RunRayspace(const std::string& arguments, std::string* stderr_text) {
  testing::TempDir tmp;
  const test_support::RayspaceRun run = test_support::RunRayspace(arguments, tmp.path());
  *stderr_text = run.err;
  return run.code;
}

TEST(SynthCliTest, FlightWritesALoadableSequence) {
  testing::TempDir tmp;
  std::string err;
  const auto dir = tmp.path() / "cli";
  ASSERT_EQ(RunRayspace(
                "synth flight -q -o " + dir.string() +
                    " --frames 2 --width 32 --height 24 --from -20 0 --to 20 0 --altitude 90 -j 2",
                &err),
            0)
      << err;
  const calib::Sequence sequence = calib::LoadSequence(dir / "views.json");
  ASSERT_EQ(sequence.views.size(), 2u);
  EXPECT_NEAR(sequence.views[1].camera.world_from_cam.translation().z(), 90, 1e-9);
  // Again without --force: refused, exit 2.
  EXPECT_EQ(RunRayspace("synth flight -q -o " + dir.string() + " --frames 2", &err), 2);
  EXPECT_NE(err.find("--force"), std::string::npos) << err;
}

std::string FileBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(SynthCliTest, SameOutputForOneAndTwoThreads) {
  testing::TempDir tmp;
  std::string err;
  const std::string args = " --frames 2 --width 40 --height 30 --pitch 50 -s 2 -q -o ";
  ASSERT_EQ(RunRayspace("synth flight -j 1" + args + (tmp.path() / "j1").string(), &err), 0) << err;
  ASSERT_EQ(RunRayspace("synth flight -j 2" + args + (tmp.path() / "j2").string(), &err), 0) << err;
  for (const char* id : {"000000", "000001"}) {
    const auto png = std::filesystem::path("images") / (std::string(id) + ".png");
    EXPECT_EQ(FileBytes(tmp.path() / "j1" / png), FileBytes(tmp.path() / "j2" / png)) << id;
    // EXR headers carry a capture date, so compare the pixels.
    const auto exr = std::filesystem::path("depth") / (std::string(id) + ".exr");
    const cv::Mat d1 = io::ReadImage(tmp.path() / "j1" / exr),
                  d2 = io::ReadImage(tmp.path() / "j2" / exr);
    ASSERT_EQ(d1.size(), d2.size());
    EXPECT_EQ(cv::norm(d1, d2, cv::NORM_INF), 0.0) << id;
  }
  // Paths in views.json are relative to its folder, so the files are equal too.
  EXPECT_EQ(FileBytes(tmp.path() / "j1" / "views.json"),
            FileBytes(tmp.path() / "j2" / "views.json"));
}

TEST(SynthCliTest, MissingObjIsAOneLineInputError) {
  testing::TempDir tmp;
  std::string err;
  EXPECT_EQ(RunRayspace("synth turntable -q --scene /nonexistent/model.obj -o " +
                            (tmp.path() / "x").string(),
                        &err),
            2);
  EXPECT_NE(err.find("/nonexistent/model.obj"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(std::filesystem::exists(tmp.path() / "x"));
}

}  // namespace
}  // namespace rayspace::scene

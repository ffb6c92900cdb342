// Faux animation (apps/animation.h): a tiny turntable of the built-in figure,
// a head fragment sweeping three views over three frames while the body keeps
// its view; frames differ where the head is and are bytewise identical where
// only the body's copy path renders; bad specs are InputErrors naming the spec
// file and field, with nothing written.
#include "apps/animation.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "base/error.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "scene/synth.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;

constexpr int kSize = 64;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("rayspace_animation_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

// 12 views of 64x64 of the figure, once per test binary.
const fs::path& Turntable() {
  static const fs::path dir = [] {
    const fs::path root = TempDir("turntable");
    scene::TurntableSynthOptions options;
    options.scene = "figure";
    options.path.radius = 3.5;
    options.path.frame_count = 12;
    options.path.image.width = kSize;
    options.path.image.height = kSize;
    options.path.image.horizontal_fov_deg = 30;
    options.output.directory = root / "seq";
    options.output.supersampling = 1;
    options.output.quiet = true;
    scene::SynthesizeTurntable(options);
    return root / "seq";
  }();
  return dir;
}

// Head = left part of view 3 (x < 36), body = right part (x > 28): they overlap
// on 28 <= x <= 36; the body alone covers x > 36.
std::string BaseLayout() {
  return R"({"version": 1, "sequence": ")" + (Turntable() / "views.json").string() +
         R"(", "output": {"width": 64, "height": 64}, "mesh": {"cell_px": 4},
  "radiance": {"proxy": "depth_maps", "views": 2},
  "fragments": [
    {"name": "head", "source": {"view": "000003"},
     "crop": [[-0.5, -0.5], [36, -0.5], [36, 63.5], [-0.5, 63.5]]},
    {"name": "body", "source": {"view": "000003"},
     "crop": [[28, -0.5], [63.5, -0.5], [63.5, 63.5], [28, 63.5]]}]})";
}

std::string Spec(const std::string& frames = "3", const std::string& fragment = "head",
                 const std::string& views = "[2, 4]", const std::string& layout = "base.json") {
  return R"({"version": 1, "layout": ")" + layout + R"(", "frames": )" + frames +
         R"(, "animate": [{"fragment": ")" + fragment + R"(", "views": )" + views +
         R"(, "motion": "once"}]})";
}

// A folder with base.json and spec.json.
fs::path MakeSpecDir(const std::string& name, const std::string& spec) {
  const fs::path dir = TempDir(name);
  WriteText(dir / "base.json", BaseLayout());
  WriteText(dir / "spec.json", spec);
  return dir;
}

TEST(Animation, SweepViews) {
  FragmentSweep sweep;
  sweep.from_view = 3;
  sweep.to_view = 9;
  sweep.motion = SweepMotion::kOnce;
  EXPECT_EQ(SweepView(sweep, 0, 4), 3);
  EXPECT_EQ(SweepView(sweep, 1, 4), 5);
  EXPECT_EQ(SweepView(sweep, 3, 4), 9);
  EXPECT_EQ(SweepView(sweep, 0, 1), 3);
  sweep.motion = SweepMotion::kPingPong;  // t = 0, 1/2, 1, 1/2 for N = 4
  EXPECT_EQ(SweepView(sweep, 0, 4), 3);
  EXPECT_EQ(SweepView(sweep, 1, 4), 6);
  EXPECT_EQ(SweepView(sweep, 2, 4), 9);
  EXPECT_EQ(SweepView(sweep, 3, 4), 6);
  EXPECT_EQ(FrameFileName("frame_%04d.png", 7), "frame_0007.png");
  EXPECT_EQ(FrameFileName("f%d.png", 12), "f12.png");
}

TEST(Animation, FramesDifferOnlyWhereTheAnimatedFragmentIs) {
  const fs::path dir = MakeSpecDir("frames", Spec());
  AnimationJob job;
  job.spec = dir / "spec.json";
  job.output_dir = dir / "out";
  job.quiet = true;
  const nlohmann::json report = RunAnimation(job);
  ASSERT_EQ(report["frames"], 3);
  ASSERT_EQ(report["frames_list"].size(), 3u);
  EXPECT_EQ(report["frames_list"][0]["views"]["head"], 2);
  EXPECT_EQ(report["frames_list"][1]["views"]["head"], 3);
  EXPECT_EQ(report["frames_list"][2]["views"]["head"], 4);
  EXPECT_EQ(report["mesh_update"], "rebuild");
  EXPECT_GT(report["frames_list"][0]["mesh"]["ray_evaluations"].get<int64_t>(), 0);
  EXPECT_GT(report["frames_list"][0]["tiling"]["triangles"]["covered"].get<int64_t>(), 0);
  EXPECT_TRUE(report.contains("violations_total"));
  EXPECT_TRUE(fs::exists(dir / "out" / "report.json"));
  EXPECT_EQ(io::ReadJsonFile(dir / "out" / "report.json"), report);

  std::vector<cv::Mat> frames;
  for (int f = 0; f < 3; ++f) {
    const fs::path file = dir / "out" / FrameFileName("frame_%04d.png", f);
    ASSERT_TRUE(fs::exists(file)) << file;
    frames.push_back(io::ReadImage(file, io::PixelType::kUint8));
    ASSERT_EQ(frames.back().cols, kSize);
    ASSERT_EQ(frames.back().rows, kSize);
  }
  // Body-only columns (x >= 40: cells whose vertices the body alone covers)
  // are copied from the same view in every frame: bytewise identical.
  const cv::Rect body_only(40, 0, kSize - 40, kSize);
  for (int f = 1; f < 3; ++f) {
    cv::Mat diff;
    cv::absdiff(frames[0](body_only), frames[f](body_only), diff);
    EXPECT_EQ(cv::norm(diff, cv::NORM_INF), 0) << "frame " << f;
  }
  // Head-only columns differ between frames (views 2, 3, 4 of a turntable).
  const cv::Rect head_only(0, 0, 28, kSize);
  for (int f = 1; f < 3; ++f) {
    cv::Mat diff;
    cv::absdiff(frames[0](head_only), frames[f](head_only), diff);
    EXPECT_GT(cv::norm(diff, cv::NORM_L1), 1000) << "frame " << f;
  }
  // The middle frame's head is view 3 = the base layout: the frame equals a
  // render of the base layout, so its head columns equal the source image's.
  const cv::Mat source = io::ReadImage(Turntable() / "images" / "000003.png", io::PixelType::kUint8);
  cv::Mat rgb;
  cv::Mat channels[4];
  cv::split(frames[1], channels);
  cv::merge(channels, 3, rgb);
  cv::Mat diff;
  cv::absdiff(rgb(head_only), source(head_only), diff);
  EXPECT_LE(cv::norm(diff, cv::NORM_INF), 1);

  // A second run into the same (now non-empty) folder is refused without --force.
  try {
    RunAnimation(job);
    ADD_FAILURE() << "no error for a non-empty output folder";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("not empty"), std::string::npos) << error.what();
  }
  job.force = true;
  EXPECT_NO_THROW(RunAnimation(job));
}

// The spec is rejected with an InputError naming spec.json (or the layout) and
// `field`, and nothing is written.
void ExpectBad(const std::string& name, const std::string& spec, const std::string& file,
               const std::string& field) {
  const fs::path dir = MakeSpecDir(name, spec);
  AnimationJob job;
  job.spec = dir / "spec.json";
  job.output_dir = dir / "out";
  job.quiet = true;
  try {
    RunAnimation(job);
    ADD_FAILURE() << "no error for " << spec;
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(file), std::string::npos) << message;
    EXPECT_NE(message.find(field), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 2) << "something was written next to the spec";
}

TEST(Animation, BadSpecs) {
  ExpectBad("unknown_fragment", Spec("3", "tail"), "spec.json", "animate[0].fragment");
  ExpectBad("view_range", Spec("3", "head", "[2, 12]"), "spec.json", "animate[0].views[1]");
  ExpectBad("view_negative", Spec("3", "head", "[-1, 4]"), "spec.json", "animate[0].views[0]");
  ExpectBad("zero_frames", Spec("0"), "spec.json", "frames");
  ExpectBad("missing_layout", Spec("3", "head", "[2, 4]", "nope.json"), "spec.json", "layout");
  ExpectBad("version", R"({"version": 2, "layout": "base.json", "frames": 3, "animate": []})",
            "spec.json", "version");
  ExpectBad("no_animate", R"({"version": 1, "layout": "base.json", "frames": 3, "animate": []})",
            "spec.json", "animate");
  ExpectBad("pattern",
            R"({"version": 1, "layout": "base.json", "frames": 3, "output": "frame.png",
                "animate": [{"fragment": "head", "views": [2, 4]}]})",
            "spec.json", "output");
  ExpectBad("motion",
            R"({"version": 1, "layout": "base.json", "frames": 3,
                "animate": [{"fragment": "head", "views": [2, 4], "motion": "spin"}]})",
            "spec.json", "animate[0].motion");
  ExpectBad("twice",
            R"({"version": 1, "layout": "base.json", "frames": 3,
                "animate": [{"fragment": "head", "views": [2, 4]},
                            {"fragment": "head", "views": [2, 4]}]})",
            "spec.json", "animate[1].fragment");
}

}  // namespace
}  // namespace rayspace::apps

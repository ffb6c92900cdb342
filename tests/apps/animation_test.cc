// Faux animation (apps/animation.h): a tiny turntable of the built-in figure,
// a head fragment sweeping three views over three frames while the body keeps
// its view; frames differ where the head is and are bytewise identical where
// only the body's copy path renders; bad specs are InputErrors naming the spec
// file and field, with nothing written.
#include "apps/animation.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "base/error.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "scene/synth.h"
#include "tests/error_of.h"

namespace rayspace::apps {
namespace {

using test_support::ErrorOf;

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

// A 64x64 layout over the turntable with the given fragments (a JSON array).
std::string LayoutWith(const std::string& fragments) {
  return R"({"version": 1, "sequence": ")" + (Turntable() / "views.json").string() +
         R"(", "output": {"width": 64, "height": 64}, "mesh": {"cell_px": 4},
  "radiance": {"proxy": "depth_maps", "views": 2}, "fragments": )" +
         fragments + "}";
}

// Head = left part of view 3 (x < 36), body = right part (x > 28): they overlap
// on 28 <= x <= 36; the body alone covers x > 36.
std::string BaseLayout() {
  return LayoutWith(R"([
    {"name": "head", "source": {"view": "000003"},
     "crop": [[-0.5, -0.5], [36, -0.5], [36, 63.5], [-0.5, 63.5]]},
    {"name": "body", "source": {"view": "000003"},
     "crop": [[28, -0.5], [63.5, -0.5], [63.5, 63.5], [28, 63.5]]}])");
}

std::string Spec(const std::string& frames = "3", const std::string& fragment = "head",
                 const std::string& views = "[2, 4]", const std::string& layout = "base.json") {
  return R"({"version": 1, "layout": ")" + layout + R"(", "frames": )" + frames +
         R"(, "animate": [{"fragment": ")" + fragment + R"(", "views": )" + views +
         R"(, "motion": "once"}]})";
}

// A quiet job for DIR/spec.json into DIR/out.
AnimationJob QuietJob(const fs::path& dir) {
  AnimationJob job;
  job.spec = dir / "spec.json";
  job.output_dir = dir / "out";
  job.quiet = true;
  return job;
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
  // Ties (t (b - a) = 2.5 in exact arithmetic) round the same way on the way
  // out and back: views [6, 12], N = 24, frames 7 and 17.
  FragmentSweep hind{"hind", 6, 12, SweepMotion::kPingPong, 0.5, std::nullopt};
  EXPECT_EQ(SweepView(hind, 7, 24), SweepView(hind, 17, 24));
  EXPECT_EQ(SweepView(hind, 7, 24), 9);
  sweep.phase = 0.5;  // starts at the far end: t = 1, 1/2, 0, 1/2
  EXPECT_EQ(SweepView(sweep, 0, 4), 9);
  EXPECT_EQ(SweepView(sweep, 1, 4), 6);
  EXPECT_EQ(SweepView(sweep, 2, 4), 3);
  EXPECT_EQ(SweepView(sweep, 3, 4), 6);
  EXPECT_EQ(FrameFileName("frame_%04d.png", 7), "frame_0007.png");
  EXPECT_EQ(FrameFileName("f%d.png", 12), "f12.png");
}

TEST(Animation, FramesDifferOnlyWhereTheAnimatedFragmentIs) {
  const fs::path dir = MakeSpecDir("frames", Spec());
  AnimationJob job = QuietJob(dir);
  const nlohmann::json report = RunAnimation(job);
  ASSERT_EQ(report["frames"], 3);
  ASSERT_EQ(report["frames_list"].size(), 3u);
  EXPECT_EQ(report["frames_list"][0]["views"]["head"], 2);
  EXPECT_EQ(report["frames_list"][1]["views"]["head"], 3);
  EXPECT_EQ(report["frames_list"][2]["views"]["head"], 4);
  EXPECT_EQ(report["mesh_update"], "rebuild_new_views");
  EXPECT_EQ(report["meshes_built"], 3);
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
  const cv::Mat source =
      io::ReadImage(Turntable() / "images" / "000003.png", io::PixelType::kUint8);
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

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The run (spec in a fresh folder, then `set` on the job) is rejected with a
// one-line InputError containing every `expected` text, and nothing is written:
// no output folder, the spec's folder as it was, an existing video unchanged.
void ExpectBadRun(const std::string& name, const std::string& spec,
                  const std::function<void(AnimationJob*)>& set,
                  const std::vector<std::string>& expected) {
  const fs::path dir = MakeSpecDir(name, spec);
  AnimationJob job = QuietJob(dir);
  set(&job);
  const auto listing = [&dir] {
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename());
    return names;
  };
  const std::set<std::string> before = listing();
  const std::string video_bytes =
      fs::is_regular_file(job.video) ? ReadBytes(job.video) : std::string();
  try {
    RunAnimation(job);
    ADD_FAILURE() << "no error for " << name;
  } catch (const InputError& error) {
    const std::string message = error.what();
    for (const std::string& text : expected) {
      EXPECT_NE(message.find(text), std::string::npos) << message;
    }
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_EQ(listing(), before) << "something was written next to the spec";
  if (!video_bytes.empty()) {
    EXPECT_EQ(ReadBytes(job.video), video_bytes);
  }
}

// The spec is rejected with an InputError naming spec.json (or the layout) and
// `field`, and nothing is written.
void ExpectBad(const std::string& name, const std::string& spec, const std::string& file,
               const std::string& field) {
  ExpectBadRun(name, spec, [](AnimationJob*) {}, {file, field});
}

// A bad video or contact-sheet option (set by `set`) on a good spec.
void ExpectBadJob(const std::string& name, const std::function<void(AnimationJob*)>& set,
                  const std::string& expected) {
  ExpectBadRun(name, Spec(), set, {expected});
}

// Two `rayspace animate` processes into one new folder at once: one writes it,
// the other refuses with one line and exit 2 (whether it finds the folder filled
// when it starts or when it moves its frames in), and leaves nothing behind.
TEST(Animation, TwoRunsIntoOneNewFolderOneRefuses) {
  const fs::path dir = MakeSpecDir("two_runs", Spec());
  auto run = [&](int i) {
    const std::string n = std::to_string(i);
    return "(" + std::string(RAYSPACE_BINARY) + " animate " + (dir / "spec.json").string() +
           " -o " + (dir / "out").string() + " -q -j 1 2>" + (dir / ("err" + n)).string() +
           "; echo $? >" + (dir / ("code" + n)).string() + ")";
  };
  ASSERT_EQ(std::system((run(1) + " & " + run(2) + " & wait").c_str()), 0);
  auto read = [&](const std::string& name) {
    std::ifstream in(dir / name);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  std::vector<std::string> codes = {read("code1"), read("code2")};
  std::sort(codes.begin(), codes.end());
  ASSERT_EQ(codes, (std::vector<std::string>{"0\n", "2\n"})) << read("err1") << read("err2");
  const std::string refusal = read(codes[0] == read("code1") ? "err2" : "err1");
  EXPECT_EQ(refusal.rfind("rayspace: error: ", 0), 0u) << refusal;
  EXPECT_EQ(std::count(refusal.begin(), refusal.end(), '\n'), 1) << refusal;
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir / "out")) {
    names.insert(entry.path().filename().string());
  }
  EXPECT_EQ(names, (std::set<std::string>{"frame_0000.png", "frame_0001.png", "frame_0002.png",
                                          "report.json"}));
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".out.partial-"), std::string::npos)
        << entry.path();
  }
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
  ExpectBad("phase",
            R"({"version": 1, "layout": "base.json", "frames": 3,
                "animate": [{"fragment": "head", "views": [2, 4], "phase": 1}]})",
            "spec.json", "animate[0].phase");
  ExpectBad("phase_once",
            R"({"version": 1, "layout": "base.json", "frames": 3,
                "animate": [{"fragment": "head", "views": [2, 4], "motion": "once",
                             "phase": 0.5}]})",
            "spec.json", "animate[0].phase");
  ExpectBad("fps_zero",
            R"({"version": 1, "layout": "base.json", "frames": 3, "fps": 0,
                "animate": [{"fragment": "head", "views": [2, 4]}]})",
            "spec.json", "fps");
  ExpectBad("fps_text",
            R"({"version": 1, "layout": "base.json", "frames": 3, "fps": "fast",
                "animate": [{"fragment": "head", "views": [2, 4]}]})",
            "spec.json", "fps");
}

}  // namespace
}  // namespace rayspace::apps

// --- Video, contact sheet, several fragments, mesh reuse, progress lines.
namespace rayspace::apps {
namespace {

// H.264 as OpenCV 4.6 configures libx264 (average bit rate of about one bit per
// pixel and frame) against the PNGs of this 64x64 figure at 25 fps: measured
// 27.7 to 29.3 dB per frame; the bound leaves a margin.
constexpr double kVideoPsnrDb = 25;

// RGB of an 8-bit RGB(A) frame, transparent pixels over black (as the video).
cv::Mat RgbOverBlack(const cv::Mat& frame) {
  cv::Mat rgb(frame.size(), CV_8UC3);
  for (int y = 0; y < frame.rows; ++y) {
    for (int x = 0; x < frame.cols; ++x) {
      const cv::Vec4b p = frame.at<cv::Vec4b>(y, x);
      for (int c = 0; c < 3; ++c) rgb.at<cv::Vec3b>(y, x)[c] = (p[c] * p[3] + 127) / 255;
    }
  }
  return rgb;
}

// stdout of a shell command; nullopt if it could not run or exited non-zero.
std::optional<std::string> Output(const std::string& command) {
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return std::nullopt;
  std::string text;
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) text.append(buffer, n);
  if (::pclose(pipe) != 0) return std::nullopt;
  return text;
}

bool HaveFfprobe() { return Output("command -v ffprobe >/dev/null 2>&1").has_value(); }

TEST(AnimationVideo, OneH264FramePerPngAndAContactSheet) {
  if (!HaveFfprobe()) GTEST_SKIP() << "ffprobe not installed (scripts/install-deps.sh installs it)";
  const fs::path dir = MakeSpecDir("video", Spec("5", "head", "[2, 6]"));
  AnimationJob job;
  job.spec = dir / "spec.json";
  job.output_dir = dir / "out";
  job.video = dir / "faux.mp4";                   // beside the folder
  job.contact_sheet = dir / "out" / "sheet.png";  // inside it
  job.fps = 25;
  job.quiet = true;
  const nlohmann::json report = RunAnimation(job);
  EXPECT_EQ(report["video"]["frames"], 5);
  EXPECT_EQ(report["video"]["codec"], "h264");

  // A real ffprobe decodes every frame and counts them.
  const std::optional<std::string> probe = Output(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=codec_name,width,height,nb_read_frames,r_frame_rate -of json '" +
      (dir / "faux.mp4").string() + "'");
  ASSERT_TRUE(probe.has_value());
  const nlohmann::json streams = nlohmann::json::parse(*probe)["streams"];
  ASSERT_EQ(streams.size(), 1u) << *probe;
  EXPECT_EQ(streams[0]["codec_name"], "h264");
  EXPECT_EQ(streams[0]["width"], kSize);
  EXPECT_EQ(streams[0]["height"], kSize);
  EXPECT_EQ(streams[0]["nb_read_frames"], "5");
  EXPECT_EQ(streams[0]["r_frame_rate"], "25/1");

  // The decoded frames are the PNGs up to H.264's loss.
  std::vector<cv::Mat> pngs;
  for (int f = 0; f < 5; ++f) {
    pngs.push_back(RgbOverBlack(
        io::ReadImage(dir / "out" / FrameFileName("frame_%04d.png", f), io::PixelType::kUint8)));
  }
  cv::VideoCapture capture((dir / "faux.mp4").string(), cv::CAP_FFMPEG);
  ASSERT_TRUE(capture.isOpened());
  cv::Mat bgr, rgb;
  for (int f = 0; f < 5; ++f) {
    ASSERT_TRUE(capture.read(bgr)) << "frame " << f;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    const double psnr = cv::PSNR(rgb, pngs[f]);
    EXPECT_GE(psnr, kVideoPsnrDb) << "frame " << f;
    // Each decoded frame is closer to its own PNG than to the next one's.
    if (f + 1 < 5) {
      EXPECT_GT(psnr, cv::PSNR(rgb, pngs[f + 1]) + 1) << "frame " << f;
    }
  }
  EXPECT_FALSE(capture.read(bgr)) << "more video frames than PNGs";

  // Contact sheet: 5 frames -> 3 columns, 2 rows of full-size thumbnails, 4 px gaps.
  const cv::Mat sheet = io::ReadImage(dir / "out" / "sheet.png", io::PixelType::kUint8);
  ASSERT_EQ(sheet.cols, 3 * kSize + 4 * 4);
  ASSERT_EQ(sheet.rows, 2 * kSize + 3 * 4);
  EXPECT_EQ(report["contact_sheet"]["columns"], 3);
  for (int f = 0; f < 5; ++f) {
    const cv::Rect cell(4 + (f % 3) * (kSize + 4), 4 + (f / 3) * (kSize + 4), kSize, kSize);
    EXPECT_EQ(cv::norm(sheet(cell), pngs[f], cv::NORM_INF), 0) << "thumbnail " << f;
  }
  const cv::Rect empty_cell(4 + 2 * (kSize + 4), 4 + (kSize + 4), kSize, kSize);
  const cv::Mat white(kSize, kSize, CV_8UC3, cv::Scalar::all(255));
  EXPECT_EQ(cv::norm(sheet(empty_cell), white, cv::NORM_INF), 0);
}

TEST(AnimationVideo, BadOptions) {
  ExpectBadJob(
      "no_folder", [](AnimationJob* j) { j->video = j->output_dir / "../nope/a.mp4"; },
      "does not exist");
  ExpectBadJob(
      "a_folder",
      [](AnimationJob* j) {
        j->video = j->spec.parent_path() / "d.mp4";
        fs::create_directory(j->video);
      },
      "is a directory");
  ExpectBadJob(
      "extension", [](AnimationJob* j) { j->video = j->spec.parent_path() / "a.avi"; }, "--video");
  ExpectBadJob(
      "sheet_extension",
      [](AnimationJob* j) { j->contact_sheet = j->spec.parent_path() / "s.jpg"; },
      "--contact-sheet");
  ExpectBadJob(
      "exists",
      [](AnimationJob* j) {
        j->video = j->spec;
        j->video.replace_extension(".mp4");
        WriteText(j->video, "mine");
      },
      "exists");
  for (const double fps : {0.0, -3.0, std::nan(""), 1e9}) {
    ExpectBadJob(
        "fps",
        [fps](AnimationJob* j) {
          j->fps = fps;
          j->video = j->spec.parent_path() / "a.mp4";
        },
        "--fps");
  }
  ExpectBadJob(
      "frame_name", [](AnimationJob* j) { j->contact_sheet = j->output_dir / "frame_0001.png"; },
      "--contact-sheet");
}

// Head (x <= 24), body (16..48) and tail (x >= 40) of view 3; head and tail sweep
// with their own motions, the body keeps its view.
std::string ThreePartLayout() {
  return LayoutWith(R"([
    {"name": "head", "source": {"view": "000003"},
     "crop": [[-0.5, -0.5], [24, -0.5], [24, 63.5], [-0.5, 63.5]]},
    {"name": "body", "source": {"view": "000003"},
     "crop": [[16, -0.5], [48, -0.5], [48, 63.5], [16, 63.5]]},
    {"name": "tail", "source": {"view": "000003"},
     "crop": [[40, -0.5], [63.5, -0.5], [63.5, 63.5], [40, 63.5]]}])");
}

TEST(AnimationFragments, TwoFragmentsMoveWithTheirOwnMotionsTheRestStaysPut) {
  const fs::path dir = TempDir("two");
  WriteText(dir / "base.json", ThreePartLayout());
  // Head: once over views 1..4; tail: ping-pong over 2..4 from a quarter loop on.
  WriteText(dir / "spec.json", R"({"version": 1, "layout": "base.json", "frames": 4,
    "animate": [{"fragment": "head", "views": [1, 4], "motion": "once"},
                {"fragment": "tail", "views": [2, 4], "phase": 0.25}]})");
  AnimationJob job = QuietJob(dir);
  const nlohmann::json report = RunAnimation(job);
  EXPECT_EQ(report["violations_total"], 0);
  const nlohmann::json& frames_list = report["frames_list"];
  ASSERT_EQ(frames_list.size(), 4u);
  const int head[] = {1, 2, 3, 4}, tail[] = {3, 4, 3, 2};
  for (int f = 0; f < 4; ++f) {
    EXPECT_EQ(frames_list[f]["views"]["head"], head[f]) << f;
    EXPECT_EQ(frames_list[f]["views"]["tail"], tail[f]) << f;
    EXPECT_FALSE(frames_list[f].contains("reused_from")) << f;
  }
  EXPECT_EQ(report["meshes_built"], 4);

  std::vector<cv::Mat> frames;
  for (int f = 0; f < 4; ++f) {
    frames.push_back(
        io::ReadImage(dir / "out" / FrameFileName("frame_%04d.png", f), io::PixelType::kUint8));
  }
  // Cells whose vertices only the head (x < 16), only the body (28..39) or only
  // the tail (x >= 52) covers.
  const cv::Rect head_only(0, 0, 16, kSize), body_only(28, 0, 12, kSize),
      tail_only(52, 0, 12, kSize);
  for (int f = 1; f < 4; ++f) {
    EXPECT_EQ(cv::norm(frames[0](body_only), frames[f](body_only), cv::NORM_INF), 0) << f;
    EXPECT_GT(cv::norm(frames[f - 1](head_only), frames[f](head_only), cv::NORM_L1), 500) << f;
    EXPECT_GT(cv::norm(frames[f - 1](tail_only), frames[f](tail_only), cv::NORM_L1), 500) << f;
  }
}

TEST(AnimationFragments, RepeatedViewsReuseTheFrameWhichEqualsAFreshRender) {
  // Ping-pong over 2..4 in 4 frames: views 2, 3, 4, 3; frame 3 reuses frame 1.
  const fs::path dir = MakeSpecDir("reuse", R"({"version": 1, "layout": "base.json",
    "frames": 4, "animate": [{"fragment": "head", "views": [2, 4]}]})");
  AnimationJob job = QuietJob(dir);
  const nlohmann::json report = RunAnimation(job);
  EXPECT_EQ(report["meshes_built"], 3);
  EXPECT_EQ(report["frames_list"][3]["views"]["head"], 3);
  EXPECT_EQ(report["frames_list"][3]["reused_from"], 1);
  EXPECT_EQ(report["frames_list"][3]["mesh_seconds"], 0.0);
  EXPECT_EQ(report["frames_list"][3]["render"], report["frames_list"][1]["render"]);
  // A separate run renders view 3 afresh as frame 0 of a one-frame sweep: the
  // copied frame 3 has its bytes.
  const fs::path fresh = MakeSpecDir("reuse_fresh", Spec("1", "head", "[3, 3]"));
  job.spec = fresh / "spec.json";
  job.output_dir = fresh / "out";
  RunAnimation(job);
  EXPECT_EQ(ReadBytes(fresh / "out" / "frame_0000.png"), ReadBytes(dir / "out" / "frame_0003.png"));
  EXPECT_NE(ReadBytes(fresh / "out" / "frame_0000.png"), ReadBytes(dir / "out" / "frame_0002.png"));
}

TEST(AnimationFragments, OneProgressLinePerFrameWhenStderrIsNotATerminal) {
  const fs::path dir = MakeSpecDir("lines", Spec());
  AnimationJob job;
  job.spec = dir / "spec.json";
  job.output_dir = dir / "out";
  job.quiet = false;
  testing::internal::CaptureStderr();  // a file: not a terminal
  RunAnimation(job);
  const std::string text = testing::internal::GetCapturedStderr();
  for (int f = 1; f <= 3; ++f) {
    EXPECT_NE(text.find("animate: frame " + std::to_string(f) + "/3 frame_000" +
                        std::to_string(f - 1) + ".png (head="),
              std::string::npos)
        << text;
  }
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 3) << text;
  EXPECT_EQ(text.find('\r'), std::string::npos) << text;
}

}  // namespace
}  // namespace rayspace::apps

// --- Parts over several machines (--part K/N, --merge).
namespace rayspace::apps {
namespace {

// Every regular file directly in `dir` (name -> bytes).
std::map<std::string, std::string> Files(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file()) files[entry.path().filename().string()] = ReadBytes(entry.path());
  }
  return files;
}

TEST(AnimationParts, PartsInAnyOrderThenMergeGiveTheSingleRunsFramesAndSheet) {
  // Ping-pong over 2..4 in 5 frames: views 2, 3, 4, 3, 2 (frame 3 reuses frame 1
  // in one run; with 2 parts, frames [2, 5) render view 3 themselves).
  const fs::path dir = MakeSpecDir("parts", R"({"version": 1, "layout": "base.json",
    "frames": 5, "animate": [{"fragment": "head", "views": [2, 4]}]})");
  AnimationJob single = QuietJob(dir);
  single.output_dir = dir / "single";
  single.contact_sheet = dir / "single" / "sheet.png";
  const nlohmann::json one = RunAnimation(single);

  AnimationJob part = QuietJob(dir);
  part.output_dir = dir / "parted";
  for (int k : {2, 1}) {
    part.part = render::Part{k, 2};
    const nlohmann::json record = RunAnimation(part);
    EXPECT_EQ(record["part"], std::to_string(k) + "/2");
  }
  EXPECT_TRUE(fs::exists(dir / "parted" / "parts" / "animate-1-of-2.json"));
  EXPECT_FALSE(fs::exists(dir / "parted" / "report.json"));

  AnimationJob merge = QuietJob(dir);
  merge.output_dir = dir / "parted";
  merge.merge = true;
  merge.contact_sheet = dir / "parted" / "sheet.png";
  const nlohmann::json merged = RunAnimation(merge);
  EXPECT_EQ(merged["parts"], 2);
  EXPECT_EQ(merged["frames"], 5);
  ASSERT_EQ(merged["frames_list"].size(), 5u);
  for (int f = 0; f < 5; ++f) {
    EXPECT_EQ(merged["frames_list"][f]["frame"], f);
    EXPECT_EQ(merged["frames_list"][f]["views"], one["frames_list"][f]["views"]);
  }
  EXPECT_EQ(merged["violations_total"], one["violations_total"]);
  EXPECT_EQ(merged["contact_sheet"]["columns"], one["contact_sheet"]["columns"]);
  EXPECT_FALSE(fs::exists(dir / "parted" / "parts"));

  const auto a = Files(dir / "single"), b = Files(dir / "parted");
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.size(), 5u + 2);  // frames, sheet.png, report.json
  for (const auto& [name, bytes] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    if (name != "report.json") {
      EXPECT_TRUE(b.at(name) == bytes) << name << " differs";
    }
  }
  // A merged folder takes no more parts and no second merge.
  part.part = render::Part{1, 2};
  EXPECT_THROW(RunAnimation(part), InputError);
  EXPECT_THROW(RunAnimation(merge), InputError);
}

// The message of the InputError `run` throws ("" if none).

TEST(AnimationParts, WrongPartsAreInputErrorsThatWriteNothing) {
  const fs::path dir = MakeSpecDir("bad_parts", Spec("3", "head", "[2, 4]"));
  AnimationJob part = QuietJob(dir);
  part.part = render::Part{1, 4};  // 4 parts of 3 frames
  EXPECT_NE(ErrorOf([&] { RunAnimation(part); }).find("more parts than the 3 frames"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out"));
  part.part = render::Part{1, 2};
  part.video = dir / "v.mp4";
  EXPECT_NE(ErrorOf([&] { RunAnimation(part); }).find("--video"), std::string::npos);
  part.video.clear();

  // A merge before every part has finished names the missing one.
  ASSERT_NO_THROW(RunAnimation(part));
  AnimationJob merge = QuietJob(dir);
  merge.merge = true;
  EXPECT_NE(ErrorOf([&] { RunAnimation(merge); }).find("part 2/2 missing"), std::string::npos);
  // A part of another part count, or of another spec, does not join this run.
  part.part = render::Part{2, 3};
  EXPECT_NE(ErrorOf([&] { RunAnimation(part); }).find("parts, this run has 3"), std::string::npos);
  WriteText(dir / "spec.json", Spec("3", "head", "[2, 5]"));
  part.part = render::Part{2, 2};
  EXPECT_NE(ErrorOf([&] { RunAnimation(part); }).find("another animation"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out" / "frame_0002.png"));
  // A file that is not a frame of this animation is never written over or mixed in.
  WriteText(dir / "spec.json", Spec("3", "head", "[2, 4]"));
  WriteText(dir / "out" / "notes.txt", "mine");
  EXPECT_NE(ErrorOf([&] { RunAnimation(part); }).find("holds notes.txt"), std::string::npos);
  EXPECT_EQ(ReadBytes(dir / "out" / "notes.txt"), "mine");
  EXPECT_FALSE(fs::exists(dir / "out" / "report.json"));
}

}  // namespace
}  // namespace rayspace::apps

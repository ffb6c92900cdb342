// End to end: a reduced `rayspace demo` (small images, few views) — the light
// field panorama against the ray-traced ground truth of the same rays, the
// output files, re-rendering its layout with `rayspace render`, and bad output.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "apps/demo.h"
#include "base/error.h"
#include "calib/sequence.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "mosaic/io/layout_json.h"
#include "mosaic/layout.h"
#include "tests/demo_run.h"
#include "tests/run_rayspace.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  return fs::temp_directory_path() / ("rayspace_e2e_" + name + "_" + std::to_string(::getpid()));
}

using test_support::SmallDemo;

using test_support::RunRayspace;

class DemoTest : public test_support::DemoRunTest<DemoTest> {
 public:
  static constexpr const char* kName = "e2e_demo";
  static DemoOptions Options(const fs::path& output) { return SmallDemo(output); }
};

TEST_F(DemoTest, LightFieldPanoramaMatchesTheRayTracedTruth) {
  const nlohmann::json& r = demo_report();
  // psnr_db is the transition bands (the light field's resampling): measured
  // 27.0 dB (depth maps) and 23.5 dB (plane z = 0) at this size; all pixels 30.6
  // dB. Bounds with ~1.5 dB of slack.
  EXPECT_GE(r["psnr_db"].get<double>(), 25.5);
  EXPECT_GE(r["psnr_db_all_pixels"].get<double>(), 29.0);
  EXPECT_GT(r["psnr_db_all_pixels"].get<double>(), r["psnr_db"].get<double>())
      << "copied regions are the source pixels themselves";
  EXPECT_GT(r["psnr_db"].get<double>(), r["psnr_db_plane_proxy"].get<double>() + 2.0)
      << "depth maps must beat a single plane where buildings stand";
  // Holes: covered pixels that no source view sees (alpha 0 by contract). At
  // 160x120 a few depth-edge pixels have every candidate on a depth curtain
  // (55 of 45600 measured); the full-size demo has none.
  EXPECT_LT(r["light_field_holes"].get<int64_t>(), r["covered_pixels"].get<int64_t>() / 200);
  // Pinhole regions are copies of their source view: only 8-bit rounding.
  EXPECT_LT(r["accuracy"]["pinhole_vs_source_max_abs_8bit"].get<double>(), 0.01);
  EXPECT_GE(r["accuracy"]["depth_maps"]["regions"]["copied"]["psnr_db"].get<double>(), 50.0);
  // Figure 10: pinholes joined by cross-slits, and a valid tiling.
  EXPECT_GT(r["triangles_per_type"]["pinhole"].get<int>(), 0);
  EXPECT_GT(r["triangles_per_type"]["xslit"].get<int>(), 0);
  EXPECT_EQ(r["table2_violations"], 0);
  EXPECT_EQ(r["tiling"]["torn_edges"], 0);
  EXPECT_EQ(r["sizes"]["views"], 16);
  EXPECT_TRUE(r["timings_s"].contains("total_s"));
}

TEST_F(DemoTest, OutputFilesExistAndParse) {
  const fs::path& dir = demo_dir();
  const nlohmann::json report = io::ReadJsonFile(dir / "report.json");
  EXPECT_EQ(report["psnr_db"], demo_report()["psnr_db"]);
  const int width = report["sizes"]["panorama"][0], height = report["sizes"]["panorama"][1];
  for (const char* name :
       {"panorama.png", "panorama_plane.png", "ground_truth.png", "layout_map.png"}) {
    const io::ImageHeader header = io::ReadImageHeader(dir / name);
    EXPECT_EQ(header.width, width) << name;
    EXPECT_EQ(header.height, height) << name;
    EXPECT_EQ(header.channels, 4) << name;
  }
  const io::ImageHeader rays = io::ReadImageHeader(dir / "rays.exr");
  EXPECT_EQ(rays.channels, 6);
  EXPECT_EQ(rays.width, width);
  const mosaic::Layout layout = mosaic::LoadLayout(dir / "layout.json");
  EXPECT_EQ(layout.width, width);
  EXPECT_EQ(layout.fragments.size(), 4u);
  EXPECT_EQ(fs::weakly_canonical(layout.sequence),
            fs::weakly_canonical(dir / "sequence" / "views.json"));
  const calib::Sequence sequence = calib::LoadSequence(dir / "sequence" / "views.json");
  EXPECT_EQ(sequence.views.size(), 16u);
  EXPECT_TRUE(sequence.views[0].depth);
  // The staging folder is gone.
  for (const auto& entry : fs::directory_iterator(dir.parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find(dir.filename().string() + ".partial"),
              std::string::npos);
  }
}

TEST_F(DemoTest, LayoutReRendersWithRayspaceRender) {
  const fs::path out = TempDir("rerender");
  fs::remove_all(out);
  fs::create_directories(out);
  const test_support::RayspaceRun result =
      RunRayspace("render " + (demo_dir() / "layout.json").string() + " -o " +
                      (out / "again.png").string() + " -q",
                  out);
  ASSERT_EQ(result.code, 0) << result.err;
  const cv::Mat again = io::ReadImage(out / "again.png", io::PixelType::kUint8);
  const cv::Mat panorama = io::ReadImage(demo_dir() / "panorama.png", io::PixelType::kUint8);
  ASSERT_EQ(again.size(), panorama.size());
  cv::Mat diff;
  cv::absdiff(again, panorama, diff);
  double max_diff = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
  EXPECT_LE(max_diff, 1.0) << "the same layout and sources give the same panorama";
  fs::remove_all(out);
}

// The copy path's AVX2 and SSE2 forms (RAYSPACE_NO_AVX2 forces SSE2) give the
// same bits for every kernel. On a CPU without AVX2 both runs take SSE2.
TEST_F(DemoTest, CopyPathAvx2AndSse2FormsGiveTheSameBits) {
  const fs::path out = TempDir("simd");
  fs::remove_all(out);
  fs::create_directories(out);
  for (const char* kernel : {"bilinear", "bicubic", "lanczos3"}) {
    SCOPED_TRACE(kernel);
    const std::string args = "render '" + (demo_dir() / "layout.json").string() +
                             "' --interpolation " + kernel + " -q -o '";
    const fs::path fast = out / (std::string(kernel) + "_fast.exr");
    const fs::path sse2 = out / (std::string(kernel) + "_sse2.exr");
    const test_support::RayspaceRun a = RunRayspace(args + fast.string() + "'", out);
    ASSERT_EQ(a.code, 0) << a.err;
    ::setenv("RAYSPACE_NO_AVX2", "1", 1);
    const test_support::RayspaceRun b = RunRayspace(args + sse2.string() + "'", out);
    ::unsetenv("RAYSPACE_NO_AVX2");
    ASSERT_EQ(b.code, 0) << b.err;
    const cv::Mat x = io::ReadImage(fast, io::PixelType::kFloat);
    const cv::Mat y = io::ReadImage(sse2, io::PixelType::kFloat);
    ASSERT_EQ(x.size(), y.size());
    EXPECT_EQ(cv::norm(x, y, cv::NORM_INF), 0.0);
  }
  fs::remove_all(out);
}

TEST(DemoOutputTest, BadOutputGivesOneLineErrorAndWritesNothing) {
  const fs::path scratch = TempDir("bad");
  fs::remove_all(scratch);
  fs::create_directories(scratch);
  // -o names an existing file.
  const fs::path file = scratch / "a_file";
  { std::ofstream(file) << "keep"; }
  test_support::RayspaceRun result =
      RunRayspace("demo -q --width 64 --height 48 -o " + file.string(), scratch);
  EXPECT_EQ(result.code, 2);
  EXPECT_NE(result.err.find("a_file"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("not a directory"), std::string::npos) << result.err;
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1);
  // A bad option: nothing is created.
  const fs::path never = scratch / "never";
  result = RunRayspace("demo -q --key-views 1 -o " + never.string(), scratch);
  EXPECT_EQ(result.code, 2);
  EXPECT_NE(result.err.find("key_views"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(never));
  // An unwritable directory (root may write anywhere: then only the above).
  if (::geteuid() != 0) {
    const fs::path locked = scratch / "locked";
    fs::create_directories(locked);
    fs::permissions(locked, fs::perms::owner_read | fs::perms::owner_exec);
    result = RunRayspace("demo -q --width 64 --height 48 -o " + (locked / "out").string(), scratch);
    EXPECT_EQ(result.code, 2) << result.err;
    EXPECT_TRUE(fs::is_empty(locked));
    fs::permissions(locked, fs::perms::owner_all);
  }
  // Nothing but our scratch files.
  size_t entries = 0;
  for (const auto& entry : fs::directory_iterator(scratch)) {
    (void)entry;
    ++entries;
  }
  EXPECT_LE(entries, 4u);  // a_file, stdout, stderr (, locked)
  fs::remove_all(scratch);
}

std::string FileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

TEST(DemoDeterminismTest, SameBytesForOneAndTwoThreads) {
  const fs::path scratch = TempDir("threads");
  fs::remove_all(scratch);
  fs::create_directories(scratch);
  const std::string small = " -q --width 96 --height 72 --spacing 15 --key-views 3 -o ";
  ASSERT_EQ(RunRayspace("demo -j 1" + small + (scratch / "one").string(), scratch).code, 0);
  ASSERT_EQ(RunRayspace("demo -j 2" + small + (scratch / "two").string(), scratch).code, 0);
  for (const char* name :
       {"panorama.png", "ground_truth.png", "layout_map.png", "rays.exr", "layout.json"}) {
    const std::string one = FileBytes(scratch / "one" / name);
    EXPECT_FALSE(one.empty()) << name;
    EXPECT_EQ(one, FileBytes(scratch / "two" / name)) << name;
  }
  fs::remove_all(scratch);
}

TEST(DemoOutputTest, BadOptionsAreInputErrors) {
  DemoOptions options = SmallDemo(TempDir("opts"));
  options.crop_fraction = 0;
  EXPECT_THROW(RunDemo(options), InputError);
  options = SmallDemo(TempDir("opts"));
  options.frame_spacing = 1000;  // fewer views than key views
  EXPECT_THROW(RunDemo(options), InputError);
  EXPECT_FALSE(fs::exists(TempDir("opts")));
}

}  // namespace
}  // namespace rayspace::apps

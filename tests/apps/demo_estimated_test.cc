// `rayspace demo --depth estimated` at a reduced size (160x120 views every ~10 m):
// the ray-traced depth maps withheld, depth estimated from the images, both
// panoramas measured against the ray-traced ground truth side by side.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "apps/demo.h"
#include "calib/sequence.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "mosaic/io/layout_json.h"
#include "tests/demo_run.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;

class DemoEstimatedTest : public test_support::DemoRunTest<DemoEstimatedTest> {
 public:
  static constexpr const char* kName = "demo_estimated";
  static DemoOptions Options(const fs::path& output) {
    DemoOptions options = test_support::SmallDemo(output);
    options.depth = DemoDepth::kEstimated;
    return options;
  }
};

TEST_F(DemoEstimatedTest, ReportsBothDepthsSideBySide) {
  const nlohmann::json& r = demo_report();
  EXPECT_EQ(r["depth_source"], "estimated");
  ASSERT_TRUE(r["psnr_db"].is_number());
  ASSERT_TRUE(r["psnr_db_ray_traced_depth"].is_number());
  ASSERT_TRUE(r["psnr_db_plane_proxy"].is_number());
  const double estimated = r["psnr_db"], ray_traced = r["psnr_db_ray_traced_depth"],
               plane = r["psnr_db_plane_proxy"];
  // Measured at this size: 23.87 dB estimated, 26.95 dB ray-traced (the plain
  // demo's number, tests/e2e/demo_test.cc), 23.49 dB with the plane. The 160x120
  // estimate is coarse (coverage 0.77, p90 error 8 %), so it only just beats the
  // plane here; the bounds keep the measured order with a little slack.
  EXPECT_GE(ray_traced, 25.5);
  EXPECT_GT(estimated, plane + 0.2) << "estimated depth must beat a single plane";
  EXPECT_LT(estimated, ray_traced) << "an estimate cannot beat the exact depth maps";
  // The estimate itself against the withheld maps (measured: coverage 0.767,
  // median relative error 0.37 %, p90 8.0 %).
  const nlohmann::json& d = r["depth_estimate"];
  EXPECT_GE(d["coverage"].get<double>(), 0.72);
  EXPECT_LE(d["median_relative_error"].get<double>(), 0.006);
  EXPECT_LE(d["p90_relative_error"].get<double>(), 0.11);
  EXPECT_GT(r["light_field"]["plane_fallback_rays"].get<int64_t>(), 0)
      << "the plane answers where the estimate has no depth";
  EXPECT_TRUE(r["accuracy"].contains("estimated_depth"));
  EXPECT_TRUE(r["accuracy"].contains("depth_maps"));
  EXPECT_TRUE(r["timings_s"].contains("depth_estimate_s"));
}

TEST_F(DemoEstimatedTest, LayoutUsesTheEstimatedSequence) {
  const fs::path& dir = demo_dir();
  const mosaic::Layout layout = mosaic::LoadLayout(dir / "layout.json");
  EXPECT_EQ(fs::weakly_canonical(layout.sequence),
            fs::weakly_canonical(dir / "estimated_depth" / "views.json"));
  const calib::Sequence estimated = calib::LoadSequence(dir / "estimated_depth" / "views.json");
  const calib::Sequence exact = calib::LoadSequence(dir / "sequence" / "views.json");
  ASSERT_EQ(estimated.views.size(), exact.views.size());
  for (size_t i = 0; i < estimated.views.size(); ++i) {
    ASSERT_TRUE(estimated.views[i].depth && estimated.views[i].confidence);
    EXPECT_EQ(fs::weakly_canonical(estimated.views[i].image),
              fs::weakly_canonical(exact.views[i].image))
        << "the images are referenced where they are";
    EXPECT_NE(fs::weakly_canonical(*estimated.views[i].depth),
              fs::weakly_canonical(*exact.views[i].depth));
  }
  // The estimated map differs from the ray-traced one (withheld, not copied).
  const cv::Mat a = io::ReadImage(*estimated.views[0].depth, io::PixelType::kFloat);
  const cv::Mat b = io::ReadImage(*exact.views[0].depth, io::PixelType::kFloat);
  EXPECT_GT(cv::norm(a, b, cv::NORM_INF), 0.0);
  const nlohmann::json report = io::ReadJsonFile(dir / "report.json");
  EXPECT_EQ(report["psnr_db"], demo_report()["psnr_db"]);
  for (const char* name : {"panorama.png", "panorama_ray_traced_depth.png"}) {
    EXPECT_TRUE(fs::is_regular_file(dir / name)) << name;
  }
}

}  // namespace
}  // namespace rayspace::apps

// The interpolation kernels end to end: a flight over analytic ground rendered
// through the light field (plane proxy, a pushbroom) and through the copy path
// (a placed, scaled view), with each kernel, measured against the exact colour of
// each pixel's ray; --interpolation overrides the layout.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <map>

#include "apps/render_job.h"
#include "flight_fixture.h"
#include "io/image_io.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;
using namespace testing;

// `fragment` over the flight with radiance `radiance`.
fs::path WriteLayout(const fs::path& dir, const std::string& name, const std::string& radiance,
                     const std::string& fragment) {
  const fs::path file = dir / name;
  std::ofstream(file) << R"({"version": 1, "sequence": "views.json",
    "output": {"width": 120, "height": 60}, "mesh": {"cell_px": 8}, "radiance": )"
                      << radiance << R"(, "fragments": [)" << fragment << "]}";
  return file;
}

const char* const kPushbroom = R"({"source": {"pushbroom": {"from_view": "0000",
    "to_view": "0002", "size": [120, 60]}}})";
// View 0001 magnified 1.3x: copied, every output pixel between source pixels.
const char* const kPlacedView = R"({"source": {"view": "0001"},
    "placement": {"translate": [-2, -17], "scale": 1.3}})";

constexpr const char* kKernels[] = {"bilinear", "bicubic", "lanczos3"};

TEST(Interpolation, BicubicAndLanczosAreCloserToTheTruthThanBilinear) {
  const fs::path dir = TempDir("interpolation");
  WriteFlight(dir, ZUp(), {-8, 0, 8});
  for (const auto& [what, fragment] :
       {std::pair{"light field, plane", kPushbroom}, std::pair{"copy path", kPlacedView}}) {
    std::map<std::string, double> psnr;
    for (const char* kernel : kKernels) {
      const fs::path layout = WriteLayout(
          dir, "layout.json",
          std::string(R"({"proxy": "plane", "interpolation": ")") + kernel + "\"}", fragment);
      const Measured m = RenderAndMeasure(dir, ZUp(), layout);
      EXPECT_GE(m.covered, 0.95) << what << " " << kernel;
      EXPECT_EQ(m.wrong_rays, 0) << what << " " << kernel;
      EXPECT_EQ(m.result.summary.at("interpolation"), kernel);
      if (std::string(what) == "copy path") {
        EXPECT_GT(m.result.panorama.copy_pixels, 5000) << kernel;
      }
      psnr[kernel] = m.psnr_db;
    }
    // Measured (8-bit sources and output, 96x72 views at 0.67 m per pixel): light
    // field, plane: bilinear 54.3 dB, bicubic 56.4 dB, lanczos3 55.5 dB; copy path
    // (view magnified 1.3x): bilinear 53.5 dB, bicubic 56.8 dB, lanczos3 55.2 dB.
    std::printf("%s: bilinear %.2f dB, bicubic %.2f dB, lanczos3 %.2f dB\n", what, psnr["bilinear"],
                psnr["bicubic"], psnr["lanczos3"]);
    EXPECT_GT(psnr["bicubic"], psnr["bilinear"] + 1.5) << what;
    EXPECT_GT(psnr["lanczos3"], psnr["bilinear"] + 0.5) << what;
  }
  fs::remove_all(dir);
}

TEST(Interpolation, TheRenderOptionOverridesTheLayout) {
  const fs::path dir = TempDir("interpolation_option");
  WriteFlight(dir, ZUp(), {-8, 0, 8});
  auto render = [&](const fs::path& layout, std::optional<scene::Interpolation> kernel,
                    const std::string& name) {
    RenderJob job;
    job.layout = layout;
    job.output = dir / name;
    job.interpolation = kernel;
    job.quiet = true;
    const RenderJobResult result = RunRenderJob(job);
    return std::pair{result.summary.at("interpolation").get<std::string>(),
                     io::ReadImage(dir / name, io::PixelType::kUint8)};
  };
  const fs::path bilinear = WriteLayout(dir, "a.json", R"({"proxy": "plane"})", kPushbroom);
  const fs::path bicubic =
      WriteLayout(dir, "b.json", R"({"proxy": "plane", "interpolation": "bicubic"})", kPushbroom);
  const auto [name_a, a] = render(bilinear, std::nullopt, "a.png");
  const auto [name_b, b] = render(bicubic, std::nullopt, "b.png");
  const auto [name_c, c] = render(bilinear, scene::Interpolation::kBicubic, "c.png");
  const auto [name_d, d] = render(bicubic, scene::Interpolation::kBilinear, "d.png");
  EXPECT_EQ(name_a, "bilinear");
  EXPECT_EQ(name_b, "bicubic");
  EXPECT_EQ(name_c, "bicubic");
  EXPECT_EQ(name_d, "bilinear");
  EXPECT_GT(cv::norm(a, b, cv::NORM_INF), 0);  // the kernels differ
  EXPECT_EQ(cv::norm(b, c, cv::NORM_INF), 0);  // the option is the layout field
  EXPECT_EQ(cv::norm(a, d, cv::NORM_INF), 0);
  fs::remove_all(dir);
}

// radiance.minification and --minification: a view zoomed out 2.5x is copied
// through its mip levels by default and without them with "none"; the option
// is the layout field.
TEST(Interpolation, TheMinificationOptionOverridesTheLayout) {
  const fs::path dir = TempDir("minification_option");
  WriteFlight(dir, ZUp(), {-8, 0, 8});
  const char* const zoomed_out = R"({"source": {"view": "0001"},
    "placement": {"translate": [20, 10], "scale": 0.4}})";
  auto render = [&](const fs::path& layout, std::optional<scene::Minification> minification,
                    const std::string& name) {
    RenderJob job;
    job.layout = layout;
    job.output = dir / name;
    job.minification = minification;
    job.quiet = true;
    const RenderJobResult result = RunRenderJob(job);
    EXPECT_GT(result.panorama.copy_pixels, 500) << name;
    return std::pair{result.summary.at("minification").get<std::string>(),
                     io::ReadImage(dir / name, io::PixelType::kUint8)};
  };
  const fs::path mip = WriteLayout(dir, "a.json", R"({"proxy": "plane"})", zoomed_out);
  const fs::path none =
      WriteLayout(dir, "b.json", R"({"proxy": "plane", "minification": "none"})", zoomed_out);
  const auto [name_a, a] = render(mip, std::nullopt, "a.png");
  const auto [name_b, b] = render(none, std::nullopt, "b.png");
  const auto [name_c, c] = render(mip, scene::Minification::kNone, "c.png");
  const auto [name_d, d] = render(none, scene::Minification::kMip, "d.png");
  EXPECT_EQ(name_a, "mip");
  EXPECT_EQ(name_b, "none");
  EXPECT_EQ(name_c, "none");
  EXPECT_EQ(name_d, "mip");
  EXPECT_GT(cv::norm(a, b, cv::NORM_INF), 0);  // the levels are read
  EXPECT_EQ(cv::norm(b, c, cv::NORM_INF), 0);  // the option is the layout field
  EXPECT_EQ(cv::norm(a, d, cv::NORM_INF), 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::apps

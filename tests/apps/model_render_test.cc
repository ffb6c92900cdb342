// Layouts that render a 3D model directly (radiance.model / radiance.builtin,
// paper sec. 5.1: "render each pixel ... by either ray tracing or querying a light
// field"): a camera fragment against the scene renderer's pinhole image of the same
// camera, the same layout rendered from a light field of that model, OBJ paths,
// errors, parts and the report.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "apps/render_job.h"
#include "base/error.h"
#include "calib/camera.h"
#include "calib/path.h"
#include "calib/sequence.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "render/parts.h"
#include "scene/render_view.h"
#include "scene/scene.h"
#include "scene/synth.h"
#include "tests/apps/flight_fixture.h"
#include "tests/pinhole_camera.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kFragmentWidth = 120, kFragmentHeight = 90;
constexpr double kRadius = 3.5, kElevationDeg = 20, kFovDeg = 40;

// A camera on the turntable circle at `angle_deg`, looking at the teapot.
calib::Camera TurntableCamera(double angle_deg, int width, int height) {
  const double a = angle_deg * M_PI / 180.0, e = kElevationDeg * M_PI / 180.0;
  const Eigen::Vector3d center(kRadius * std::cos(e) * std::cos(a),
                               kRadius * std::cos(e) * std::sin(a), kRadius * std::sin(e));
  calib::Camera camera;
  camera.width = width;
  camera.height = height;
  camera.intrinsics.fx = camera.intrinsics.fy =
      calib::FocalFromHorizontalFov(width, kFovDeg * M_PI / 180.0);
  camera.intrinsics.cx = (width - 1) / 2.0;
  camera.intrinsics.cy = (height - 1) / 2.0;
  camera.world_from_cam = calib::LookAt(center, -center, Eigen::Vector3d::UnitZ());
  return camera;
}

json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json CameraFragment(const calib::Camera& camera) {
  return {{"name", "camera"}, {"source", {{"camera", calib::CameraToJson(camera)}}}};
}

// Two fragments side by side: a virtual pinhole camera half-way between two
// source views, and a GLC whose three generators are pixel rays of three cameras
// (so it is no pinhole); `radiance` names the source.
// `offset_deg` turns every camera about the turntable axis (a wrong pose).
json TwoFragmentLayout(const json& radiance, const std::string& sequence, double offset_deg = 0) {
  json fragments = json::array();
  fragments.push_back(
      CameraFragment(TurntableCamera(5 + offset_deg, kFragmentWidth, kFragmentHeight)));
  json generators = json::array();
  const double angles[3] = {35, 15, 35};
  const Eigen::Vector2d pixels[3] = {{0, 0}, {kFragmentWidth - 1, 0}, {0, kFragmentHeight - 1}};
  for (int g = 0; g < 3; ++g) {
    const glc::Ray ray = calib::PixelToRay(
        TurntableCamera(angles[g] + offset_deg, kFragmentWidth, kFragmentHeight), pixels[g]);
    generators.push_back({{"pixel", json::array({pixels[g].x(), pixels[g].y()})},
                          {"origin", Vec(ray.origin)},
                          {"direction", Vec(ray.direction)}});
  }
  fragments.push_back(
      {{"name", "glc"},
       {"source",
        {{"glc",
          {{"size", json::array({kFragmentWidth, kFragmentHeight})}, {"generators", generators}}}}},
       {"placement", {{"translate", json::array({kFragmentWidth, 0})}}}});
  json layout = {{"version", 1},
                 {"output", {{"width", 2 * kFragmentWidth}, {"height", kFragmentHeight}}},
                 {"mesh", {{"cell_px", 8}}},
                 {"supersampling", 2},
                 {"radiance", radiance},
                 {"fragments", fragments}};
  if (!sequence.empty()) layout["sequence"] = sequence;
  return layout;
}

RenderJobResult Render(const fs::path& layout, const fs::path& output) {
  RenderJob job;
  job.layout = layout;
  job.output = output;
  job.pixel_type = io::PixelType::kFloat;
  job.quiet = true;
  return RunRenderJob(job);
}

std::string ErrorOf(const RenderJob& job) {
  try {
    RunRenderJob(job);
  } catch (const InputError& error) {
    return error.what();
  }
  return "(no error)";
}

TEST(ModelRender, CameraFragmentEqualsThePinholeRenderOfTheScene) {
  const fs::path dir = testing::TempDir("model_pinhole");
  constexpr int kSamples = 2;
  const calib::Camera camera = TurntableCamera(30, 96, 72);
  const json layout = {{"version", 1},
                       {"output", {{"width", camera.width}, {"height", camera.height}}},
                       {"mesh", {{"cell_px", 8}}},
                       {"supersampling", kSamples},
                       {"radiance", {{"builtin", "teapot"}}},
                       {"fragments", json::array({CameraFragment(camera)})}};
  io::WriteJsonFileAtomic(dir / "layout.json", layout);
  const RenderJobResult result = Render(dir / "layout.json", dir / "out.exr");
  EXPECT_EQ(result.panorama.copy_pixels, 0);
  EXPECT_EQ(result.panorama.uncovered_pixels, 0);
  const cv::Mat image = io::ReadImage(dir / "out.exr");

  // The scene renderer's image of the same camera and samples. It fills a miss
  // with the sky colour; the render's pixels are premultiplied (a miss adds 0).
  const auto scene = scene::MakeBuiltinScene("teapot", 1);
  const scene::ViewRender truth = scene::RenderView(*scene, camera, {kSamples});
  const Eigen::Vector3f sky = scene->description().sky_rgb;
  // The frame normal is the camera's optical axis (a lone pinhole fragment), so
  // the (s,t,u,v) of its rays are affine in the pixel and the mesh interpolates
  // them exactly, up to double rounding: a sample's ray differs from
  // calib::PixelToRay by ~1e-15 relative, which moves a hit by far less than
  // the float colour rounding except for a ray that grazes a triangle edge.
  // Reason for the tolerances: 1e-5 is float rounding of the colour sums; a
  // silhouette sample that flips would change its pixel by >= 1/4 of a colour
  // step (kSamples^2 = 4 samples), so at most a few such pixels are allowed.
  constexpr float kColourTolerance = 1e-5f;
  double max_difference = 0;
  int differing = 0, seen = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec4f p = image.at<cv::Vec4f>(y, x);
      const float alpha = truth.alpha.at<float>(y, x);
      const cv::Vec3f rgb = truth.rgb.at<cv::Vec3f>(y, x);
      seen += alpha > 0;
      float worst = std::abs(p[3] - alpha);
      for (int c = 0; c < 3; ++c) {
        const float expected = rgb[c] - (1 - alpha) * sky[c];
        worst = std::max(worst, std::abs(p[c] - expected));
      }
      max_difference = std::max(max_difference, static_cast<double>(worst));
      differing += worst > kColourTolerance;
    }
  }
  std::cout << "camera fragment vs pinhole render: max difference " << max_difference << ", "
            << differing << " of " << image.total() << " pixels above " << kColourTolerance << "\n";
  EXPECT_GT(seen, static_cast<int>(image.total() / 8)) << "the camera should see the teapot";
  EXPECT_LE(differing, 3);
  fs::remove_all(dir);
}

struct Comparison {
  double psnr_db = 0;  // over the pixels where both images see the object
  double agree = 0;    // those pixels over the pixels where either does
  int64_t both = 0;
};

// PSNR of two premultiplied RGBA renders over the background colour `sky`,
// after a Gaussian low-pass of `sigma_px` on both (0: none), over the pixels
// where both see the object: a colour other than the background (the ray tracer
// leaves the background transparent; the light field answers it with the views'
// own background, opaque). 0.01: the views' sky is that colour in 8 bits (within
// 0.002); the teapot's shades are farther from it.
Comparison Compare(const cv::Mat& a_in, const cv::Mat& b_in, double sigma_px,
                   const Eigen::Vector3f& sky) {
  const auto over_sky = [&](const cv::Mat& in) {
    cv::Mat out = in.clone();
    for (int y = 0; y < out.rows; ++y) {
      for (int x = 0; x < out.cols; ++x) {
        cv::Vec4f& p = out.at<cv::Vec4f>(y, x);
        for (int c = 0; c < 3; ++c) p[c] += (1 - p[3]) * sky[c];
        p[3] = 1;
      }
    }
    if (sigma_px > 0) cv::GaussianBlur(out, out, cv::Size(0, 0), sigma_px);
    return out;
  };
  const cv::Mat a = over_sky(a_in), b = over_sky(b_in);
  Comparison result;
  int64_t either = 0;
  double squared = 0;
  for (int y = 0; y < a.rows; ++y) {
    for (int x = 0; x < a.cols; ++x) {
      const cv::Vec4f p = a.at<cv::Vec4f>(y, x), q = b.at<cv::Vec4f>(y, x);
      const auto object = [&](const cv::Vec4f& v) {
        const float off_sky =
            std::max({std::abs(v[0] - sky[0]), std::abs(v[1] - sky[1]), std::abs(v[2] - sky[2])});
        return off_sky > 0.01f;
      };
      const bool seen_a = object(p), seen_b = object(q);
      if (seen_a || seen_b) ++either;
      if (!(seen_a && seen_b)) continue;
      ++result.both;
      for (int c = 0; c < 3; ++c) squared += std::pow(p[c] - q[c], 2);
    }
  }
  result.psnr_db = 10 * std::log10(1.0 / (squared / (3.0 * std::max<int64_t>(result.both, 1))));
  result.agree =
      static_cast<double>(result.both) / static_cast<double>(std::max<int64_t>(either, 1));
  return result;
}

TEST(ModelRender, ModelAndLightFieldOfItDifferOnlyByResampling) {
  const fs::path dir = testing::TempDir("model_vs_light_field");
  // The light field: the teapot on a turntable, a view every 10 degrees from -10
  // to 40 (the arc the fragments look from), with ray-traced depth maps (what
  // `rayspace synth turntable` writes).
  scene::TurntableSynthOptions synth;
  synth.scene = "teapot";
  synth.path.radius = kRadius;
  synth.path.elevation_deg = kElevationDeg;
  synth.path.start_deg = -10;
  synth.path.end_deg = 40;
  synth.path.frame_count = 6;
  synth.path.image.width = 320;
  synth.path.image.height = 240;
  synth.path.image.horizontal_fov_deg = kFovDeg;
  synth.output.directory = dir / "seq";
  synth.output.quiet = true;
  scene::SynthesizeTurntable(synth);

  io::WriteJsonFileAtomic(dir / "model.json", TwoFragmentLayout({{"builtin", "teapot"}}, ""));
  io::WriteJsonFileAtomic(
      dir / "light_field.json",
      TwoFragmentLayout({{"proxy", "depth_maps"}, {"views", 2}}, "seq/views.json"));
  const RenderJobResult model = Render(dir / "model.json", dir / "model.exr");
  const RenderJobResult light_field = Render(dir / "light_field.json", dir / "light_field.exr");

  // The model is ray traced everywhere: no copy path, no light field.
  EXPECT_EQ(model.panorama.copy_pixels, 0);
  EXPECT_EQ(model.panorama.ray_pixels + model.panorama.uncovered_pixels, model.panorama.pixels);
  EXPECT_TRUE(model.summary.contains("radiance"));
  EXPECT_FALSE(model.summary.contains("proxy"));
  EXPECT_EQ(model.summary["radiance"]["ray_traced"]["builtin"], "teapot");
  // Same layout, same mesh and tiling.
  EXPECT_EQ(model.summary["mesh"]["triangles"], light_field.summary["mesh"]["triangles"]);
  EXPECT_EQ(model.summary["tiling"]["triangles"], light_field.summary["tiling"]["triangles"]);

  // The same layout with every camera turned by 1 degree: what a wrong ray (a
  // mis-placed fragment, a pose convention off) looks like next to resampling.
  io::WriteJsonFileAtomic(dir / "turned.json", TwoFragmentLayout({{"builtin", "teapot"}}, "", 1.0));
  Render(dir / "turned.json", dir / "turned.exr");

  const cv::Mat a = io::ReadImage(dir / "model.exr");
  const cv::Mat b = io::ReadImage(dir / "light_field.exr");
  const cv::Mat turned = io::ReadImage(dir / "turned.exr");
  ASSERT_EQ(a.size(), b.size());
  // Colour differs by resampling only: bilinear lookups in 8-bit source views
  // (themselves 2x2 supersampled, 320 x 240 against fragments of 120 x 90 at the
  // same field of view), blended across two views at depth-map precision, while
  // the model is point sampled 2x2 per pixel. The fine checker and glyph textures
  // sit near the sampling limit, where those filters differ most; after the same
  // Gaussian low-pass (sigma 1 px) on both images that part is gone.
  const Eigen::Vector3f sky = scene::MakeBuiltinScene("teapot", 1)->description().sky_rgb;
  const Comparison raw = Compare(a, b, 0, sky), smooth = Compare(a, b, 1.0, sky);
  const Comparison wrong = Compare(turned, b, 0, sky), wrong_smooth = Compare(turned, b, 1.0, sky);
  ASSERT_GT(raw.both, static_cast<int64_t>(a.total() / 8)) << "the fragments should see the teapot";
  std::cout << "model vs light field: PSNR " << raw.psnr_db << " dB (low-passed " << smooth.psnr_db
            << " dB) over " << raw.both << " pixels, coverage agreement " << raw.agree
            << "; cameras turned by 1 degree: " << wrong.psnr_db << " dB (low-passed "
            << wrong_smooth.psnr_db << " dB), agreement " << wrong.agree << "\n";
  // Measured on the development machine: 21.6 dB (low-passed 32.3 dB), coverage
  // agreement 0.982; the cameras turned by 1 degree: 19.1 dB (32.1 dB), agreement
  // 0.982. The bounds leave 1.6 dB, 2.3 dB and 0.012 of margin, and the turned
  // cameras fail the first (so a wrong ray of that size would): a turn about the
  // turntable's axis moves the teapot's texture, hardly its silhouette.
  constexpr double kMinPsnrDb = 20.0, kMinLowPassedPsnrDb = 30.0, kMinAgreement = 0.97;
  EXPECT_GT(raw.psnr_db, kMinPsnrDb);
  EXPECT_GT(smooth.psnr_db, kMinLowPassedPsnrDb);
  EXPECT_GT(raw.agree, kMinAgreement);
  EXPECT_LT(wrong.psnr_db, kMinPsnrDb);
  fs::remove_all(dir);
}

// A 2 m square at z = 0 facing +z and a camera 5 m above it, in `dir`.
json SquareLayout(const fs::path& dir) {
  fs::create_directories(dir / "models");
  std::ofstream(dir / "models" / "square.obj") << "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n"
                                                  "f 1 2 3\nf 1 3 4\n";
  const calib::Camera camera = test_support::PinholeCamera(
      64, 48, 40, calib::LookAt({0, 0, 5}, {0, 0, -1}, Eigen::Vector3d::UnitY()));  // nadir
  return {{"version", 1},
          {"output", {{"width", 64}, {"height", 48}}},
          {"radiance", {{"model", "models/square.obj"}}},
          {"fragments", json::array({CameraFragment(camera)})}};
}

TEST(ModelRender, ObjModelPathIsRelativeToTheLayout) {
  const fs::path dir = testing::TempDir("model_obj");
  io::WriteJsonFileAtomic(dir / "layout.json", SquareLayout(dir));
  RenderJob job;
  job.layout = dir / "layout.json";
  job.output = dir / "out.exr";
  job.pixel_type = io::PixelType::kFloat;
  job.report = dir / "report.json";
  job.layout_map = dir / "map.png";
  job.layout_overlay = dir / "overlay.png";
  job.strip_rows = 16;  // the overlay's picture is gathered strip by strip
  job.export_rays = dir / "rays.npy";
  job.quiet = true;
  const RenderJobResult result = RunRenderJob(job);
  EXPECT_EQ(result.summary["radiance"]["triangles"], 2);
  // The overlay: the picture over white, its luminance halfway to white, tinted
  // 30 % pinhole blue (the 16 px mesh has no edge within 3 px of these pixels).
  const cv::Mat image = io::ReadImage(dir / "out.exr");
  const cv::Mat overlay = io::ReadImage(dir / "overlay.png", io::PixelType::kUint8);
  ASSERT_EQ(overlay.size(), cv::Size(64, 48));
  ASSERT_EQ(overlay.type(), CV_8UC3);
  for (const cv::Point p : {cv::Point(5, 40), cv::Point(28, 25)}) {  // empty; the square
    const cv::Vec4f c = image.at<cv::Vec4f>(p);
    double grey = 0;
    for (int k = 0; k < 3; ++k)
      grey += std::array{0.299, 0.587, 0.114}[k] * 255 * (c[k] + 1 - c[3]);
    const double faded = 0.5 * grey + 127.5;
    const cv::Vec3b blue = mosaic::LayoutColor(glc::GlcType::kPinhole);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(overlay.at<cv::Vec3b>(p)[k], 0.7 * faded + 0.3 * blue[k], 2.0) << p << " " << k;
    }
  }
  // The square spans |x|, |y| <= 1 m = 8 px around the centre at 5 m with f = 40:
  // the centre is covered, the corners see nothing.
  EXPECT_GT(image.at<cv::Vec4f>(23, 31)[3], 0.99f);
  EXPECT_EQ(image.at<cv::Vec4f>(0, 0)[3], 0.0f);
  EXPECT_TRUE(fs::exists(dir / "map.png"));
  EXPECT_TRUE(fs::exists(dir / "rays.npy"));
  // The report names the model (no proxy, no views per ray: nothing is looked up
  // in source views).
  const json report = io::ReadJsonFile(dir / "report.json");
  EXPECT_EQ(report["radiance"]["ray_traced"]["model"], (dir / "models/square.obj").string());
  EXPECT_FALSE(report.contains("proxy"));
  EXPECT_FALSE(report.contains("views_per_ray"));
  EXPECT_FALSE(report.contains("accuracy"));
  EXPECT_EQ(report["panorama"]["copy_pixels"], 0);
  fs::remove_all(dir);
}

TEST(ModelRender, PartsOfAModelLayoutMergeIntoTheWholeImage) {
  const fs::path dir = testing::TempDir("model_parts");
  io::WriteJsonFileAtomic(dir / "layout.json", SquareLayout(dir));
  const RenderJobResult whole = Render(dir / "layout.json", dir / "whole.exr");
  std::vector<fs::path> parts;
  for (int k = 1; k <= 3; ++k) {
    RenderJob job;
    job.layout = dir / "layout.json";
    job.output = dir / ("part" + std::to_string(k) + ".exr");
    job.part = render::Part{k, 3};
    job.quiet = true;
    const RenderJobResult part = RunRenderJob(job);
    EXPECT_TRUE(part.summary.contains("part"));
    parts.push_back(job.output);
  }
  // The part source hash covers the OBJ: the parts are one render's.
  render::MergeOptions merge;
  merge.pixel_type = io::PixelType::kFloat;  // as `whole`
  const render::PartHeader header = render::MergeParts(parts, dir / "merged.exr", merge);
  EXPECT_EQ(header.full_height, 48);
  const cv::Mat a = io::ReadImage(dir / "whole.exr"), b = io::ReadImage(dir / "merged.exr");
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  fs::remove_all(dir);
}

TEST(ModelRender, RenderErrorsNameTheLayoutAndTheField) {
  const fs::path dir = testing::TempDir("model_errors");
  json layout = SquareLayout(dir);
  io::WriteJsonFileAtomic(dir / "layout.json", layout);
  RenderJob job;
  job.layout = dir / "layout.json";
  job.output = dir / "out.png";
  job.quiet = true;
  // Options that need a sequence's source views are refused, nothing written.
  RenderJob truth = job;
  truth.ground_truth = dir / "truth.png";
  EXPECT_NE(ErrorOf(truth).find("--ground-truth: "), std::string::npos) << ErrorOf(truth);
  RenderJob planes = job;
  planes.sampling_planes = true;
  EXPECT_NE(ErrorOf(planes).find("--sampling-planes: "), std::string::npos) << ErrorOf(planes);
  EXPECT_FALSE(fs::exists(dir / "out.png"));
  EXPECT_FALSE(fs::exists(dir / "truth.png"));

  // An OBJ that exists but does not parse: one line naming the layout, the field
  // and the OBJ's own error (its file and line).
  std::ofstream(dir / "models" / "square.obj") << "v 0 0 0\nv 1 0 0\nf 1 2 7\n";
  const std::string message = ErrorOf(job);
  EXPECT_NE(message.find((dir / "layout.json").string() + ": radiance.model: "), std::string::npos)
      << message;
  EXPECT_NE(message.find("square.obj"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "out.png"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::apps

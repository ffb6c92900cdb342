// The tiler: copy path vs source view, ray path vs exact rays, determinism
// across thread counts, strips vs whole image, exported rays, uncovered policy.
#include "render/tiler.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <OpenImageIO/imageio.h>

#include "base/error.h"
#include "io/image_io.h"
#include "mosaic/layout.h"
#include "tests/mosaic/test_doubles.h"

namespace rayspace::render {
namespace {

namespace fs = std::filesystem;
using mosaic::testing::GroundPlane;
using mosaic::testing::ImageViews;

struct Fixture {
  calib::Camera camera = mosaic::testing::NadirCamera({3, -2, 20}, 64, 48, 40);
  calib::Sequence sequence = mosaic::testing::MakeSequence(
      {camera, mosaic::testing::NadirCamera({9, -2, 20}, 64, 48, 40)});
  GroundPlane ground;
  ImageViews views{ground, sequence};
};

mosaic::Layout OneViewLayout(const Eigen::Affine2d& placement, int width, int height, int cell) {
  mosaic::Layout layout;
  layout.where = "test.json";
  layout.width = width;
  layout.height = height;
  layout.cell_px = cell;
  mosaic::FragmentSpec f;
  f.kind = mosaic::FragmentKind::kView;
  f.view = "0000";
  f.output_from_fragment = placement;
  layout.fragments.push_back(f);
  return layout;
}

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("rayspace_tiler_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

TEST(Tiler, IdentityPlacedViewIsCopiedExactly) {
  Fixture fx;
  const mosaic::RayMesh mesh =
      mosaic::BuildMesh(OneViewLayout(Eigen::Affine2d::Identity(), 64, 48, 8), fx.sequence);
  RenderOptions options;
  options.quiet = true;
  const RenderResult result = Render(mesh, fx.ground, &fx.views, options);
  EXPECT_EQ(result.stats.copy_pixels, 64 * 48);
  EXPECT_EQ(result.stats.ray_pixels, 0);
  EXPECT_EQ(result.stats.rays_sampled, 0);
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const cv::Vec4f got = result.rgba.at<cv::Vec4f>(y, x);
      const cv::Vec3b want = fx.views.image(0).at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(got[c], want[c] / 255.0f, 1e-6) << x << "," << y;
      ASSERT_EQ(got[3], 1.0f);
    }
  }
}

TEST(Tiler, PlacedViewMatchesTheViewUpToResampling) {
  Fixture fx;
  const Eigen::Affine2d placement = mosaic::MakePlacement({20, 4}, 12, {0.9, 1.1});
  const mosaic::RayMesh mesh = mosaic::BuildMesh(OneViewLayout(placement, 90, 70, 6), fx.sequence);
  RenderOptions options;
  options.quiet = true;
  const RenderResult copy = Render(mesh, fx.ground, &fx.views, options);
  EXPECT_GT(copy.stats.copy_pixels, 2000);
  EXPECT_EQ(copy.stats.ray_pixels, 0);
  // Reference: the ground colour seen by the view's exact ray at each pixel.
  double max_error = 0;
  int compared = 0;
  for (int y = 0; y < 70; ++y) {
    for (int x = 0; x < 90; ++x) {
      const Eigen::Vector2d source = placement.inverse() * Eigen::Vector2d(x, y);
      if (source.x() < 0 || source.y() < 0 || source.x() > 63 || source.y() > 47) continue;
      const glc::Ray ray = calib::PixelToRay(fx.camera, source);
      const Eigen::Vector3d hit = ray.origin - ray.origin.z() / ray.direction.z() * ray.direction;
      const Eigen::Vector3f want = mosaic::testing::GroundColor(hit.x(), hit.y());
      const cv::Vec4f got = copy.rgba.at<cv::Vec4f>(y, x);
      if (got[3] == 0) continue;  // triangle reaching outside the crop: uncovered
      ASSERT_EQ(got[3], 1.0f);
      for (int c = 0; c < 3; ++c)
        max_error = std::max(max_error, double(std::abs(got[c] - want[c])));
      ++compared;
    }
  }
  EXPECT_GT(compared, 2000);
  // Bilinear interpolation error of a sinusoid a sin(k . x) sampled every h: at
  // most a |k|^2 h^2 / 8 = 0.4 * (0.73 rad/m * 0.5 m/px)^2 / 8 = 0.0067 (the
  // widest-band channel; the source is sampled at 0.5 m per pixel), plus the
  // source images' 8-bit rounding, 0.5 / 255.
  EXPECT_LT(max_error, 0.0075 + 0.5 / 255);

  // The ray path through the same mesh (interpolated pinhole rays) agrees too.
  options.use_copy_path = false;
  const RenderResult rays = Render(mesh, fx.ground, &fx.views, options);
  EXPECT_EQ(rays.stats.copy_pixels, 0);
  cv::Mat difference;
  cv::absdiff(rays.rgba, copy.rgba, difference);
  double worst = 0;
  cv::minMaxLoc(difference.reshape(1), nullptr, &worst);
  EXPECT_LT(worst, 0.02);
}

TEST(Tiler, ExportedRaysOfAPinholeFragmentArePixelToRay) {
  Fixture fx;
  const Eigen::Affine2d placement = mosaic::MakePlacement({10, 6}, -20, {1.3, 1.3});
  const mosaic::RayMesh mesh = mosaic::BuildMesh(OneViewLayout(placement, 100, 90, 8), fx.sequence);
  RenderOptions options;
  options.quiet = true;
  options.export_rays = true;
  for (const ViewSampler* sampler :
       {static_cast<const ViewSampler*>(&fx.views), static_cast<const ViewSampler*>(nullptr)}) {
    const RenderResult result = Render(mesh, fx.ground, sampler, options);
    ASSERT_EQ(result.rays.type(), CV_32FC(6));
    int checked = 0;
    for (int y = 0; y < 90; ++y) {
      for (int x = 0; x < 100; ++x) {
        const float* r = result.rays.ptr<float>(y) + 6 * x;
        const int triangle = mosaic::TriangleAt(mesh, x, y);
        if (mosaic::CopyFragment(mesh, triangle) < 0) {
          bool covered = true;
          for (int v : mesh.triangles[triangle]) covered = covered && mesh.vertices[v].covered;
          if (!covered) {
            for (int c = 0; c < 6; ++c) EXPECT_EQ(r[c], 0.0f);
          }
          continue;
        }
        const glc::Ray want =
            calib::PixelToRay(fx.camera, placement.inverse() * Eigen::Vector2d(x, y));
        for (int c = 0; c < 3; ++c) {
          ASSERT_NEAR(r[c], want.origin[c], 1e-5);
          ASSERT_NEAR(r[3 + c], want.direction[c], 1e-6);
        }
        ++checked;
      }
    }
    EXPECT_GT(checked, 3000);
  }
}

TEST(Tiler, WithoutASamplerCopyTrianglesUseTheViewsExactRays) {
  Fixture fx;
  const Eigen::Affine2d placement = mosaic::MakePlacement({5, 5}, 8, {1.0, 1.0});
  const mosaic::RayMesh mesh = mosaic::BuildMesh(OneViewLayout(placement, 80, 60, 8), fx.sequence);
  RenderOptions options;
  options.quiet = true;
  const RenderResult result = Render(mesh, fx.ground, nullptr, options);
  EXPECT_EQ(result.stats.view_samples, 0);
  EXPECT_GT(result.stats.rays_sampled, 2000);
  for (int y = 0; y < 60; y += 3) {
    for (int x = 0; x < 80; x += 3) {
      if (mosaic::CopyFragment(mesh, mosaic::TriangleAt(mesh, x, y)) < 0) continue;
      const glc::Ray ray =
          calib::PixelToRay(fx.camera, placement.inverse() * Eigen::Vector2d(x, y));
      const Eigen::Vector3d hit = ray.origin - ray.origin.z() / ray.direction.z() * ray.direction;
      const Eigen::Vector3f want = mosaic::testing::GroundColor(hit.x(), hit.y());
      const cv::Vec4f got = result.rgba.at<cv::Vec4f>(y, x);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 1e-6);
    }
  }
}

// Two overlapping views blended: a mesh with ray-path triangles.
// Two overlapping views on a uniform grid of 5 px cells or, with `adaptive`,
// on cells adapted between 2 and 32 px (mosaic/adaptive_cells.h).
mosaic::RayMesh BlendedMesh(const Fixture& fx, bool adaptive = false) {
  mosaic::Layout layout = OneViewLayout(Eigen::Affine2d::Identity(), 130, 60, 5);
  if (adaptive) layout.adaptive_cells = mosaic::AdaptiveCellSpec{2, 32, 0.05};
  mosaic::FragmentSpec second;
  second.kind = mosaic::FragmentKind::kView;
  second.view = "0001";
  second.crop = {{0, 0}, {63, 2}, {60, 47}, {3, 40}};
  second.output_from_fragment = mosaic::MakePlacement({48, 6}, 5, {1.05, 1.0});
  layout.fragments.push_back(second);
  return mosaic::BuildMesh(layout, fx.sequence);
}

TEST(Tiler, OutputDoesNotDependOnTheThreadCount) {
  Fixture fx;
  for (bool adaptive : {false, true})
    for (int samples : {1, 2}) {  // 1: copied rows written straight to the output
      SCOPED_TRACE(adaptive ? "adapted cells" : "uniform cells");
      const mosaic::RayMesh mesh = BlendedMesh(fx, adaptive);
      RenderOptions options;
      options.quiet = true;
      options.supersampling = samples;
      options.tile_px = 16;
      options.export_rays = true;
      RenderResult one, four;
      tbb::task_arena(1).execute([&] { one = Render(mesh, fx.ground, &fx.views, options); });
      tbb::task_arena(4).execute([&] { four = Render(mesh, fx.ground, &fx.views, options); });
      EXPECT_GT(one.stats.ray_pixels, 500);
      EXPECT_GT(one.stats.copy_pixels, 500);
      EXPECT_EQ(cv::norm(one.rgba, four.rgba, cv::NORM_INF), 0.0);
      EXPECT_EQ(cv::norm(one.rays.reshape(1), four.rays.reshape(1), cv::NORM_INF), 0.0);
      // Tile size is not part of the result either.
      options.tile_px = 37;
      const RenderResult other_tiles = Render(mesh, fx.ground, &fx.views, options);
      EXPECT_EQ(cv::norm(one.rgba, other_tiles.rgba, cv::NORM_INF), 0.0);
    }
}

// Adapted cells render what the fine grid they come from renders, up to their
// tolerance (0.05 px of displacement on the ground), with far fewer cells.
TEST(Tiler, AdaptedCellsRenderTheirFineGrid) {
  Fixture fx;
  // Two views side by side, their overlap a band across the whole height (a
  // flight's strips): the blend curves along x only. An adapted grid's lines run
  // across the whole image, so a slanted border or a blend that curves in both
  // directions keeps fine lines along its extent.
  mosaic::Layout layout = OneViewLayout(Eigen::Affine2d::Identity(), 110, 48, 2);
  mosaic::FragmentSpec second;
  second.kind = mosaic::FragmentKind::kView;
  second.view = "0001";
  second.output_from_fragment = mosaic::MakePlacement({40, 0}, 0, {1.05, 1.0});
  layout.fragments.push_back(second);
  const mosaic::RayMesh fine = mosaic::BuildMesh(layout, fx.sequence);
  layout.adaptive_cells = mosaic::AdaptiveCellSpec{2, 32, 0.05};
  const mosaic::RayMesh adapted = mosaic::BuildMesh(layout, fx.sequence);
  EXPECT_LT(adapted.triangles.size() * 4, fine.triangles.size());
  RenderOptions options;
  options.quiet = true;
  options.use_copy_path = false;  // every pixel through its interpolated ray
  const RenderResult a = Render(fine, fx.ground, nullptr, options);
  const RenderResult b = Render(adapted, fx.ground, nullptr, options);
  // The ground's texture changes by at most ~0.1 per pixel: 0.05 px moves a
  // colour by about 0.005.
  EXPECT_LT(cv::norm(a.rgba, b.rgba, cv::NORM_INF), 0.02);
  // Uniform cells of the same count miss that: the bound can fail.
  layout.adaptive_cells.reset();
  layout.cell_px = 16;
  const RenderResult c =
      Render(mosaic::BuildMesh(layout, fx.sequence), fx.ground, nullptr, options);
  EXPECT_GT(cv::norm(a.rgba, c.rgba, cv::NORM_INF), 0.02);
}

// A sampler that cannot pin its images: the copy path goes through SampleView.
class UnpinnableViews : public ViewSampler {
 public:
  explicit UnpinnableViews(const ImageViews& views) : views_(views) {}
  void SampleView(size_t view_index, std::span<const Eigen::Vector2d> pixels,
                  std::span<scene::RaySample> out) const override {
    views_.SampleView(view_index, pixels, out);
  }

 private:
  const ImageViews& views_;
};

TEST(Tiler, PinnedCopyEqualsTheSampleViewCopy) {
  Fixture fx;
  const UnpinnableViews unpinnable(fx.views);
  const Eigen::Affine2d placement = mosaic::MakePlacement({20, 4}, 12, {0.9, 1.1});
  const mosaic::RayMesh mesh = mosaic::BuildMesh(OneViewLayout(placement, 90, 70, 6), fx.sequence);
  for (scene::Interpolation kernel :
       {scene::Interpolation::kBilinear, scene::Interpolation::kBicubic,
        scene::Interpolation::kLanczos3}) {
    fx.views.kernel = kernel;
    SCOPED_TRACE(ToString(kernel));
    for (int samples : {1, 2}) {
      for (bool transparent : {true, false}) {
        RenderOptions options;
        options.quiet = true;
        options.supersampling = samples;
        options.uncovered_transparent = transparent;
        options.uncovered_rgb = {0.25f, 0.5f, 0.75f};
        const RenderResult pinned = Render(mesh, fx.ground, &fx.views, options);
        const RenderResult sampled = Render(mesh, fx.ground, &unpinnable, options);
        EXPECT_GT(pinned.stats.copy_pixels, 2000);
        EXPECT_EQ(pinned.stats.copy_pixels, sampled.stats.copy_pixels);
        EXPECT_EQ(pinned.stats.view_samples, sampled.stats.view_samples);
        // The source position is stepped along a run in one and evaluated per
        // pixel in the other: equal up to rounding.
        EXPECT_LT(cv::norm(pinned.rgba, sampled.rgba, cv::NORM_INF), 1e-5);
      }
    }
  }
}

// The copy path with each kernel: the light field's lookup of the same source
// position (CopyRow = CopySample = SampleRgb8 of the pinned image's kernel), and
// bicubic and Lanczos-3 closer than bilinear to the view's exact colours.
TEST(Tiler, CopyPathUsesThePinnedImagesKernel) {
  Fixture fx;
  const Eigen::Affine2d placement = mosaic::MakePlacement({20, 4}, 12, {0.9, 1.1});
  const mosaic::RayMesh mesh = mosaic::BuildMesh(OneViewLayout(placement, 90, 70, 6), fx.sequence);
  const Eigen::Affine2d source_from_output = placement.inverse();
  std::map<scene::Interpolation, double> squared;
  for (scene::Interpolation kernel :
       {scene::Interpolation::kBilinear, scene::Interpolation::kBicubic,
        scene::Interpolation::kLanczos3}) {
    SCOPED_TRACE(ToString(kernel));
    fx.views.kernel = kernel;
    RenderOptions options;
    options.quiet = true;
    const RenderResult copy = Render(mesh, fx.ground, &fx.views, options);
    EXPECT_GT(copy.stats.copy_pixels, 2000);
    int compared = 0;
    double worst = 0;
    for (int y = 0; y < 70; ++y) {
      for (int x = 0; x < 90; ++x) {
        const cv::Vec4f got = copy.rgba.at<cv::Vec4f>(y, x);
        if (got[3] == 0) continue;
        const Eigen::Vector2d source = source_from_output * Eigen::Vector2d(x, y);
        scene::RaySample want;
        fx.views.SampleView(0, std::span(&source, 1), std::span(&want, 1));
        for (int c = 0; c < 3; ++c) worst = std::max(worst, double(std::abs(got[c] - want.rgb[c])));
        if (source.x() < 2 || source.y() < 2 || source.x() > 61 || source.y() > 45) continue;
        const glc::Ray ray = calib::PixelToRay(fx.camera, source);
        const Eigen::Vector3d hit = ray.origin - ray.origin.z() / ray.direction.z() * ray.direction;
        const Eigen::Vector3f truth = mosaic::testing::GroundColor(hit.x(), hit.y());
        for (int c = 0; c < 3; ++c) squared[kernel] += std::pow(got[c] - truth[c], 2);
        ++compared;
      }
    }
    EXPECT_GT(compared, 1500);
    // The placement is stepped along a run in the tiler and applied per pixel
    // here: equal up to the rounding of the source position.
    EXPECT_LT(worst, 1e-5);
  }
  EXPECT_LT(squared[scene::Interpolation::kBicubic], squared[scene::Interpolation::kBilinear]);
  EXPECT_LT(squared[scene::Interpolation::kLanczos3], squared[scene::Interpolation::kBilinear]);
}

TEST(Tiler, SupersamplingAveragesSubpixelSamples) {
  Fixture fx;
  const mosaic::RayMesh mesh =
      mosaic::BuildMesh(OneViewLayout(Eigen::Affine2d::Identity(), 64, 48, 8), fx.sequence);
  RenderOptions options;
  options.quiet = true;
  options.use_copy_path = false;
  options.supersampling = 3;
  const RenderResult result = Render(mesh, fx.ground, nullptr, options);
  EXPECT_EQ(result.stats.rays_sampled, 64 * 48 * 9);
  // Pixel (10, 20): mean of the 3 x 3 sub-samples rendered one by one.
  options.supersampling = 1;
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  for (double dy : {-1.0 / 3, 0.0, 1.0 / 3}) {
    for (double dx : {-1.0 / 3, 0.0, 1.0 / 3}) {
      const auto m = mosaic::TriangleRayMap(mesh, mosaic::TriangleAt(mesh, 10 + dx, 20 + dy));
      const glc::Ray ray = glc::FromTwoPlane(mesh.frame, m * Eigen::Vector3d(10 + dx, 20 + dy, 1));
      scene::RaySample s;
      fx.ground.Sample(std::span(&ray, 1), std::span(&s, 1));
      sum += s.rgb;
    }
  }
  const cv::Vec4f got = result.rgba.at<cv::Vec4f>(20, 10);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], sum[c] / 9, 1e-5);
  RenderOptions too_many;
  too_many.supersampling = 17;
  EXPECT_THROW(Render(mesh, fx.ground, nullptr, too_many), InputError);
}

TEST(Tiler, SamplingWeightsGiveTheWeightedRayPerPixel) {
  Fixture fx;
  const mosaic::RayMesh mesh = BlendedMesh(fx);
  RenderOptions options;
  options.quiet = true;
  options.export_rays = true;
  options.use_copy_path = false;
  const RenderResult uniform = Render(mesh, fx.ground, &fx.views, options);
  // Equal weights change nothing (up to rounding of the division).
  options.sampling_weights.assign(mesh.vertices.size(), 3.0);
  const RenderResult equal = Render(mesh, fx.ground, &fx.views, options);
  EXPECT_LT(cv::norm(uniform.rays.reshape(1), equal.rays.reshape(1), cv::NORM_INF), 1e-4);
  // Varying weights: every pixel's ray is sum a_i w_i r_i / sum a_i w_i.
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    options.sampling_weights[v] = 1.0 + 0.5 * std::sin(0.37 * static_cast<double>(v));
  }
  const RenderResult weighted = Render(mesh, fx.ground, &fx.views, options);
  int checked = 0;
  for (int y = 0; y < mesh.height; y += 3) {
    for (int x = 0; x < mesh.width; x += 3) {
      const int t = mosaic::TriangleAt(mesh, x, y);
      const auto& tri = mesh.triangles[t];
      if (!mesh.vertices[tri[0]].covered || !mesh.vertices[tri[1]].covered ||
          !mesh.vertices[tri[2]].covered) {
        continue;
      }
      Eigen::Matrix3d pixels;
      for (int k = 0; k < 3; ++k) pixels.col(k) << mesh.positions[tri[k]], 1.0;
      const Eigen::Vector3d a = pixels.inverse() * Eigen::Vector3d(x, y, 1);
      Eigen::Vector4d sum = Eigen::Vector4d::Zero();
      double norm = 0;
      for (int k = 0; k < 3; ++k) {
        const double w = options.sampling_weights[tri[k]];
        sum += a[k] * w * mesh.vertices[tri[k]].stuv;
        norm += a[k] * w;
      }
      const glc::Ray want = glc::FromTwoPlane(mesh.frame, sum / norm);
      const Eigen::Vector3d d = want.direction.normalized();
      const float* r = weighted.rays.ptr<float>(y) + 6 * x;
      for (int c = 0; c < 3; ++c) {
        ASSERT_NEAR(r[c], want.origin[c], 1e-4);
        ASSERT_NEAR(r[3 + c], d[c], 1e-6);
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
  EXPECT_GT(cv::norm(uniform.rays.reshape(1), weighted.rays.reshape(1), cv::NORM_INF), 1e-3);
}

TEST(Tiler, UncoveredPolicy) {
  Fixture fx;
  // The view placed in the left part of a wider output: the rest is uncovered.
  const mosaic::RayMesh mesh =
      mosaic::BuildMesh(OneViewLayout(Eigen::Affine2d::Identity(), 100, 48, 8), fx.sequence);
  RenderOptions options;
  options.quiet = true;
  const RenderResult transparent = Render(mesh, fx.ground, &fx.views, options);
  EXPECT_EQ(transparent.rgba.at<cv::Vec4f>(10, 90), cv::Vec4f(0, 0, 0, 0));
  EXPECT_GT(transparent.stats.uncovered_pixels, 30 * 48);
  options.uncovered_transparent = false;
  options.uncovered_rgb = {1.0f, 0.5f, 0.25f};
  const RenderResult colored = Render(mesh, fx.ground, &fx.views, options);
  EXPECT_EQ(colored.rgba.at<cv::Vec4f>(10, 90), cv::Vec4f(1.0f, 0.5f, 0.25f, 1.0f));
  EXPECT_EQ(colored.rgba.at<cv::Vec4f>(10, 10), transparent.rgba.at<cv::Vec4f>(10, 10));
}

TEST(Tiler, StripOutputEqualsWholeImageOutput) {
  Fixture fx;
  // Adapted cells: strips start in cells of several heights.
  const mosaic::RayMesh adapted = BlendedMesh(fx, true);
  {
    RenderOptions options;
    options.quiet = true;
    ASSERT_EQ(adapted.cell_px, 0);
    const RenderResult whole = Render(adapted, fx.ground, &fx.views, options);
    const fs::path dir = TempDir("adapted_strips");
    io::WriteImage(dir / "whole.exr", whole.rgba, io::DefaultPixelTypeFor("whole.exr"));
    const cv::Mat a = io::ReadImage(dir / "whole.exr", io::PixelType::kFloat);
    for (int rows : {1, 7, 13}) {
      options.strip_rows = rows;
      RenderFiles files;
      files.image = dir / "strips.exr";
      RenderToFiles(adapted, fx.ground, &fx.views, options, files);
      const cv::Mat b = io::ReadImage(files.image, io::PixelType::kFloat);
      EXPECT_EQ(cv::norm(a.reshape(1), b.reshape(1), cv::NORM_INF), 0.0) << rows;
    }
    fs::remove_all(dir);
  }
  const mosaic::RayMesh mesh = BlendedMesh(fx);
  const fs::path dir = TempDir("strips");
  RenderOptions options;
  options.quiet = true;
  options.supersampling = 2;
  options.export_rays = true;
  const RenderResult whole = Render(mesh, fx.ground, &fx.views, options);
  for (const std::string name : {"out.png", "out.tif", "out.exr"}) {
    io::WriteImage(dir / ("whole_" + name), whole.rgba, io::DefaultPixelTypeFor(name));
    options.strip_rows = 7;  // not a multiple of anything
    RenderFiles files;
    files.image = dir / ("strips_" + name);
    // Both ray formats: EXR read back by channel name, .npy in stored order.
    files.rays = dir / ("rays_" + name + (name == "out.tif" ? ".npy" : ".exr"));
    const RenderStats stats = RenderToFiles(mesh, fx.ground, &fx.views, options, files);
    EXPECT_EQ(stats.pixels, whole.stats.pixels);
    EXPECT_EQ(stats.copy_pixels, whole.stats.copy_pixels);
    const cv::Mat a = io::ReadImage(dir / ("whole_" + name), io::PixelType::kFloat);
    const cv::Mat b = io::ReadImage(files.image, io::PixelType::kFloat);
    ASSERT_EQ(a.type(), b.type()) << name;
    EXPECT_EQ(cv::norm(a.reshape(1), b.reshape(1), cv::NORM_INF), 0.0) << name;
    const cv::Mat rays = io::ReadImageChannels(*files.rays, kRayChannelNames);
    ASSERT_EQ(rays.channels(), 6);
    EXPECT_EQ(cv::norm(rays.reshape(1), whole.rays.reshape(1), cv::NORM_INF), 0.0);
    // The strips' .npy equals io::WriteImage of the whole image, byte for byte.
    if (files.rays->extension() == ".npy") {
      io::WriteImage(dir / "whole_rays.npy", whole.rays, io::PixelType::kFloat);
      EXPECT_EQ(ReadBytes(*files.rays), ReadBytes(dir / "whole_rays.npy"));
    }
  }
  // The EXR's channels as other tools see them: named, no alpha.
  {
    auto input = OIIO::ImageInput::open((dir / "rays_out.exr.exr").string());
    ASSERT_TRUE(input);
    EXPECT_EQ(input->spec().alpha_channel, -1);
    for (const std::string& channel : kRayChannelNames) {
      EXPECT_GE(input->spec().channelindex(channel), 0) << channel;
    }
  }
  // No temporary files left behind.
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_NE(entry.path().filename().string()[0], '.') << entry.path();
  }
  fs::remove_all(dir);
}

TEST(Tiler, BadOutputFormatsFailBeforeWriting) {
  Fixture fx;
  const mosaic::RayMesh mesh =
      mosaic::BuildMesh(OneViewLayout(Eigen::Affine2d::Identity(), 64, 48, 8), fx.sequence);
  const fs::path dir = TempDir("formats");
  RenderOptions options;
  options.quiet = true;
  RenderFiles png_half{dir / "a.png", io::PixelType::kHalf, std::nullopt, {}};
  EXPECT_THROW(RenderToFiles(mesh, fx.ground, &fx.views, options, png_half), InputError);
  RenderFiles jpeg{dir / "a.jpg", std::nullopt, std::nullopt, {}};
  EXPECT_THROW(RenderToFiles(mesh, fx.ground, &fx.views, options, jpeg), InputError);
  RenderFiles rays_png{dir / "a.png", std::nullopt, dir / "rays.png", {}};
  EXPECT_THROW(RenderToFiles(mesh, fx.ground, &fx.views, options, rays_png), InputError);
  RenderFiles unknown{dir / "a.nosuchformat", std::nullopt, std::nullopt, {}};
  EXPECT_THROW(RenderToFiles(mesh, fx.ground, &fx.views, options, unknown), InputError);
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::render

// LightField: view selection, exact reproduction of source rays, plane vs
// depth-map proxy on an analytic two-depth scene, bounded cache memory, bad input.
#include "lightfield/light_field.h"

#include <gtest/gtest.h>

#include <tbb/parallel_for.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "base/error.h"
#include "calib/camera.h"
#include "io/image_io.h"
#include "render/copy_path.h"
#include "tests/pinhole_camera.h"

namespace rayspace::lightfield {
namespace {

namespace fs = std::filesystem;

// Analytic scene: textured ground z = 0 and a floating square plateau (top face
// only) at z = kPlateauZ over |x|, |y| < kPlateauHalf. Low-frequency colours so
// that bilinear resampling is accurate away from the plateau's edge.
constexpr double kPlateauZ = 15;
constexpr double kPlateauHalf = 8;
constexpr double kAltitude = 40;

struct Truth {
  Eigen::Vector3f rgb;
  double t;  // ray parameter of the hit
  bool plateau;
};

Truth TraceAnalytic(const glc::Ray& ray) {
  const double t_top = (kPlateauZ - ray.origin.z()) / ray.direction.z();
  const Eigen::Vector3d top = ray.origin + t_top * ray.direction;
  if (t_top > 0 && std::abs(top.x()) < kPlateauHalf && std::abs(top.y()) < kPlateauHalf) {
    return {Eigen::Vector3f(0.85f, static_cast<float>(0.45 + 0.3 * std::sin(0.6 * top.x())),
                            static_cast<float>(0.3 + 0.2 * std::cos(0.5 * top.y()))),
            t_top, true};
  }
  const double t = -ray.origin.z() / ray.direction.z();
  const Eigen::Vector3d p = ray.origin + t * ray.direction;
  return {Eigen::Vector3f(static_cast<float>(0.5 + 0.3 * std::sin(0.7 * p.x())),
                          static_cast<float>(0.5 + 0.3 * std::cos(0.5 * p.y())), 0.35f),
          t, false};
}

// A nadir camera at (x, y, kAltitude): camera x = world +x, y = world -y, z = -z.
calib::Camera NadirCamera(double x, double y, int width = 96, int height = 72) {
  calib::Camera camera;
  camera.width = width;
  camera.height = height;
  camera.intrinsics.fx = camera.intrinsics.fy = 60;
  camera.intrinsics.cx = (width - 1) / 2.0;
  camera.intrinsics.cy = (height - 1) / 2.0;
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  camera.world_from_cam.linear() = r;
  camera.world_from_cam.translation() = Eigen::Vector3d(x, y, kAltitude);
  return camera;
}

// Renders the analytic scene into DIR/images, DIR/depth for cameras at x = xs;
// the depth maps unknown (0) at the pixels `unknown` selects.
calib::Sequence WriteSequence(const fs::path& dir, const std::vector<double>& xs,
                              bool with_depth = true,
                              const std::function<bool(int x, int y)>& unknown = nullptr) {
  fs::create_directories(dir / "images");
  fs::create_directories(dir / "depth");
  calib::Sequence sequence;
  sequence.kind = calib::SequenceKind::kFlightPath;
  for (size_t i = 0; i < xs.size(); ++i) {
    calib::View view;
    view.id = std::to_string(i);
    view.camera = NadirCamera(xs[i], 0);
    cv::Mat rgb(view.camera.height, view.camera.width, CV_32FC3);
    cv::Mat depth(view.camera.height, view.camera.width, CV_32FC1);
    for (int y = 0; y < view.camera.height; ++y) {
      for (int x = 0; x < view.camera.width; ++x) {
        const glc::Ray ray = calib::PixelToRay(view.camera, Eigen::Vector2d(x, y));
        const Truth truth = TraceAnalytic(ray);
        rgb.at<cv::Vec3f>(y, x) = cv::Vec3f(truth.rgb.x(), truth.rgb.y(), truth.rgb.z());
        // z along the optical axis (unit direction: t is the distance).
        depth.at<float>(y, x) =
            static_cast<float>(truth.t * ray.direction.dot(calib::OpticalAxis(view.camera)));
        if (unknown && unknown(x, y)) depth.at<float>(y, x) = 0;
      }
    }
    view.image = dir / "images" / (view.id + ".png");
    io::WriteImage(view.image, rgb, io::PixelType::kUint8);
    if (with_depth) {
      view.depth = dir / "depth" / (view.id + ".exr");
      io::WriteImage(*view.depth, depth, io::PixelType::kFloat);
    }
    sequence.views.push_back(view);
  }
  return sequence;
}

class LightFieldTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("rayspace_lf_test_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    std::vector<double> xs;
    for (int i = 0; i < 9; ++i) xs.push_back(-16 + 4 * i);
    sequence_ = new calib::Sequence(WriteSequence(*dir_ / "seq", xs));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete sequence_;
  }
  static fs::path* dir_;
  static calib::Sequence* sequence_;
};
fs::path* LightFieldTest::dir_ = nullptr;
calib::Sequence* LightFieldTest::sequence_ = nullptr;

TEST_F(LightFieldTest, SelectsTheViewWithTheSmallestAngle) {
  LightFieldOptions options;
  options.views = 3;
  const LightField field(*sequence_, options);
  // Rays from off-path points towards the ground; the best view by brute force
  // (angle between the ray and the view's ray to the ground point) must be first.
  const std::vector<Eigen::Vector3d> origins = {
      {1.3, 2.0, 40}, {-9.1, -3.0, 38}, {14.2, 1.0, 41}, {-0.2, 0.0, 45}};
  const std::vector<Eigen::Vector3d> directions = {
      {0.1, -0.05, -1}, {-0.2, 0.1, -1}, {0.0, 0.0, -1}, {0.05, 0.02, -1}};
  for (size_t r = 0; r < origins.size(); ++r) {
    const glc::Ray ray{origins[r], directions[r]};
    const Eigen::Vector3d ground =
        ray.origin + (-ray.origin.z() / ray.direction.z()) * ray.direction;
    int best = -1;
    double best_angle = 1e9;
    for (size_t v = 0; v < sequence_->views.size(); ++v) {
      const auto& camera = sequence_->views[v].camera;
      if (!calib::WorldToPixel(camera, ground)) continue;
      const Eigen::Vector3d to = ground - calib::CameraCenter(camera);
      const double angle = std::atan2(to.cross(ray.direction).norm(), to.dot(ray.direction));
      if (angle < best_angle) {
        best_angle = angle;
        best = static_cast<int>(v);
      }
    }
    const auto selected = field.SelectViews(ray);
    ASSERT_EQ(selected.size(), 3u) << "ray " << r;
    EXPECT_EQ(selected[0].view, best) << "ray " << r;
    EXPECT_NEAR(selected[0].angle_rad, best_angle, 1e-12);
    double sum = 0;
    for (size_t i = 0; i < selected.size(); ++i) {
      sum += selected[i].weight;
      if (i > 0) {
        EXPECT_GE(selected[i].angle_rad, selected[i - 1].angle_rad);
        EXPECT_LE(selected[i].weight, selected[i - 1].weight);
      }
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }
}

// Options blending k views with `proxy` (the rest the defaults).
LightFieldOptions OptionsFor(DepthProxy proxy, int k) {
  LightFieldOptions options;
  options.views = k;
  options.proxy = proxy;
  return options;
}

TEST_F(LightFieldTest, SourcePixelRayReturnsThatPixel) {
  for (DepthProxy proxy : {DepthProxy::kPlane, DepthProxy::kDepthMaps}) {
    for (int k : {1, 2}) {
      const LightField field(*sequence_, OptionsFor(proxy, k));
      const size_t view = 5;
      const calib::Camera& camera = sequence_->views[view].camera;
      const cv::Mat image = io::ReadImage(sequence_->views[view].image, io::PixelType::kUint8);
      std::vector<glc::Ray> rays;
      std::vector<cv::Vec3b> expected;
      for (int y = 3; y < camera.height; y += 11) {
        for (int x = 2; x < camera.width; x += 7) {
          rays.push_back(calib::PixelToRay(camera, Eigen::Vector2d(x, y)));
          expected.push_back(image.at<cv::Vec3b>(y, x));
        }
      }
      std::vector<scene::RaySample> out(rays.size());
      field.Sample(rays, out);
      for (size_t i = 0; i < rays.size(); ++i) {
        ASSERT_EQ(out[i].alpha, 1.0f) << i;
        for (int c = 0; c < 3; ++c) {
          // k = 1: exactly the pixel; k = 2: the exact view weighs > 1 - 1e-5.
          EXPECT_NEAR(out[i].rgb[c], expected[i][c] / 255.0f, 2e-5f)
              << "proxy " << static_cast<int>(proxy) << " k " << k << " ray " << i;
        }
      }
    }
  }
}

TEST_F(LightFieldTest, SampleViewIsBilinearAndTransparentOutside) {
  const LightField field(*sequence_, {});
  const cv::Mat image = io::ReadImage(sequence_->views[2].image, io::PixelType::kUint8);
  const std::vector<Eigen::Vector2d> pixels = {
      {10, 20}, {10.5, 20}, {10.25, 20.75}, {-0.5, -0.5}, {95.5, 71.5}, {-0.6, 3}, {3, 71.6}};
  std::vector<scene::RaySample> out(pixels.size());
  field.SampleView(2, pixels, out);
  auto at = [&](int x, int y, int c) { return image.at<cv::Vec3b>(y, x)[c] / 255.0f; };
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(out[0].rgb[c], at(10, 20, c), 1e-6f);
    EXPECT_NEAR(out[1].rgb[c], 0.5f * (at(10, 20, c) + at(11, 20, c)), 1e-6f);
    const float expected = 0.75f * 0.25f * at(10, 20, c) + 0.25f * 0.25f * at(11, 20, c) +
                           0.75f * 0.75f * at(10, 21, c) + 0.25f * 0.75f * at(11, 21, c);
    EXPECT_NEAR(out[2].rgb[c], expected, 1e-5f);
    EXPECT_NEAR(out[3].rgb[c], at(0, 0, c), 1e-6f);  // border: clamped
    EXPECT_NEAR(out[4].rgb[c], at(95, 71, c), 1e-6f);
  }
  EXPECT_EQ(out[0].alpha, 1.0f);
  EXPECT_EQ(out[3].alpha, 1.0f);
  EXPECT_EQ(out[5].alpha, 0.0f);
  EXPECT_EQ(out[6].alpha, 0.0f);
}

// Every lookup of the light field reads with options.interpolation: SampleView
// is SampleRgb8 of that kernel on the decoded image, and the pinned image the
// copy path reads carries the same kernel.
TEST_F(LightFieldTest, SampleViewAndPinnedImagesUseTheKernel) {
  const cv::Mat image = io::ReadImage(sequence_->views[2].image, io::PixelType::kUint8);
  const std::vector<Eigen::Vector2d> pixels = {{10.3, 20.6}, {0.2, 70.9}, {-0.4, 3.5}, {50, 30}};
  for (scene::Interpolation kernel :
       {scene::Interpolation::kBilinear, scene::Interpolation::kBicubic,
        scene::Interpolation::kLanczos3}) {
    LightFieldOptions options;
    options.interpolation = kernel;
    const LightField field(*sequence_, options);
    std::vector<scene::RaySample> out(pixels.size());
    field.SampleView(2, pixels, out);
    const std::optional<render::PinnedViewImage> pinned = field.PinViewImage(2);
    ASSERT_TRUE(pinned.has_value());
    EXPECT_EQ(pinned->kernel, kernel);
    for (size_t i = 0; i < pixels.size(); ++i) {
      const Eigen::Vector3f want = render::SampleRgb8(kernel, image.ptr<uint8_t>(), image.cols,
                                                      image.rows, pixels[i].x(), pixels[i].y());
      EXPECT_EQ(out[i].rgb, want) << ToString(kernel) << " " << i;
      EXPECT_EQ(render::CopySample(*pinned, pixels[i].x(), pixels[i].y()).rgb, want);
    }
  }
}

// How clearly source view `camera` sees world point p: the distance (metres) by
// which the line of sight passes outside the plateau's top (negative: through
// it, hidden); -inf outside the image. Points within kMarginal of a silhouette
// are neither clearly seen nor clearly hidden (a pixel there mixes both).
constexpr double kMarginal = 1.0;  // metres, ~2.4 px at the plateau's depth
double Clearance(const calib::Camera& camera, const Eigen::Vector3d& p) {
  if (!calib::WorldToPixel(camera, p)) return -std::numeric_limits<double>::infinity();
  const Eigen::Vector3d c = calib::CameraCenter(camera);
  if (p.z() >= kPlateauZ) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d q = c + (kPlateauZ - c.z()) / (p.z() - c.z()) * (p - c);
  return std::max(std::abs(q.x()), std::abs(q.y())) - kPlateauHalf;
}
// The best clearance over all views.
double BestClearance(const calib::Sequence& sequence, const Eigen::Vector3d& p) {
  double best = -std::numeric_limits<double>::infinity();
  for (const auto& view : sequence.views) best = std::max(best, Clearance(view.camera, p));
  return best;
}

// Rays of a novel nadir camera between the source views (off the flight line).
struct NovelErrors {
  double ground = 0, plateau = 0;  // mean |rgb error| over pixels of each surface
  double plateau_depth = 0;        // mean relative error of the returned t on the plateau
  int ground_n = 0, plateau_n = 0, uncovered = 0;
};

NovelErrors RenderNovel(const LightField& field) {
  const calib::Camera novel = NadirCamera(2.0, 2.5);
  std::vector<glc::Ray> rays;
  for (int y = 0; y < novel.height; ++y) {
    for (int x = 0; x < novel.width; ++x)
      rays.push_back(calib::PixelToRay(novel, Eigen::Vector2d(x, y)));
  }
  std::vector<scene::RaySample> out(rays.size());
  field.Sample(rays, out);
  NovelErrors e;
  for (size_t i = 0; i < rays.size(); ++i) {
    const Truth truth = TraceAnalytic(rays[i]);
    // Skip the plateau's rim (2 m band) where both proxies blur the edge.
    const Eigen::Vector3d hit = rays[i].origin + truth.t * rays[i].direction;
    const double rim = std::abs(std::max(std::abs(hit.x()), std::abs(hit.y())) - kPlateauHalf);
    if (rim < 2.0) continue;
    // Only points some source view clearly sees can be reproduced.
    if (BestClearance(field.sequence(), hit) < kMarginal) continue;
    if (out[i].alpha == 0) {
      ++e.uncovered;
      continue;
    }
    const double error = (out[i].rgb - truth.rgb).cwiseAbs().mean();
    if (truth.plateau) {
      e.plateau += error;
      e.plateau_depth += std::abs(out[i].depth - truth.t) / truth.t;
      ++e.plateau_n;
    } else {
      e.ground += error;
      ++e.ground_n;
    }
  }
  e.ground /= std::max(e.ground_n, 1);
  e.plateau /= std::max(e.plateau_n, 1);
  e.plateau_depth /= std::max(e.plateau_n, 1);
  return e;
}

TEST_F(LightFieldTest, DepthMapsBeatThePlaneOnATwoDepthScene) {
  LightFieldOptions plane_options;
  plane_options.proxy = DepthProxy::kPlane;
  LightFieldOptions depth_options;
  depth_options.proxy = DepthProxy::kDepthMaps;
  const NovelErrors plane = RenderNovel(LightField(*sequence_, plane_options));
  const NovelErrors depth = RenderNovel(LightField(*sequence_, depth_options));
  ASSERT_GT(plane.plateau_n, 300);
  ASSERT_GT(plane.ground_n, 1000);
  EXPECT_EQ(depth.uncovered, 0);
  EXPECT_EQ(plane.uncovered, 0);
  // The ground is the plane: both proxies are right there (8-bit + bilinear).
  EXPECT_LT(plane.ground, 0.01);
  EXPECT_LT(depth.ground, 0.01);
  // The plateau is 15 m above the plane, so the plane proxy fetches the wrong
  // texture and depth; the depth maps find the plateau.
  EXPECT_LT(depth.plateau, 0.01);
  EXPECT_LT(depth.plateau_depth, 1e-3);
  EXPECT_GT(plane.plateau, 5 * depth.plateau);
  EXPECT_GT(plane.plateau_depth, 0.3);
}

TEST_F(LightFieldTest, DepthMapsSampleEachViewWhereItSeesTheHit) {
  // Oblique novel rays onto the plateau and the ground: every selected view must
  // be sampled at the projection of the true hit point, and report its t.
  LightFieldOptions options;
  options.proxy = DepthProxy::kDepthMaps;
  options.views = 3;
  const LightField field(*sequence_, options);
  int checked = 0;
  for (double x = -14; x <= 14; x += 0.7) {
    for (double y : {-12.0, -3.0, 0.5, 6.0}) {
      // Origins far off the path, rays 20-30 degrees from the vertical.
      const Eigen::Vector3d origin(x + 9, y + 12, kAltitude + 7);
      const Eigen::Vector3d target(x, y, 0);
      const glc::Ray ray{origin, 2.5 * (target - origin)};  // not unit
      const Truth truth = TraceAnalytic(ray);
      const Eigen::Vector3d hit = ray.origin + truth.t * ray.direction;
      const double rim = std::abs(std::max(std::abs(hit.x()), std::abs(hit.y())) - kPlateauHalf);
      if (rim < 1.0 || BestClearance(*sequence_, hit) < kMarginal) continue;
      for (const auto& selected : field.SelectViews(ray)) {
        const auto& camera = sequence_->views[selected.view].camera;
        if (Clearance(camera, hit) < kMarginal) continue;  // this view: at an edge
        const auto expected = calib::WorldToPixel(camera, hit);
        ASSERT_TRUE(expected);
        EXPECT_LT((selected.pixel - *expected).norm(), 0.05) << x << " " << y;
        EXPECT_NEAR(selected.t, truth.t, 1e-3 * truth.t);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 100);
}

TEST_F(LightFieldTest, DepthMapsHandleOcclusion) {
  // Oblique rays that pass beside the plateau and hit the ground behind it (as
  // seen from the flight line): most source views see the plateau where the
  // ray sees ground. The plane proxy is exact for the ground (z = 0) but does
  // not know about occlusion, so it fetches plateau colours; the depth maps
  // reject the occluded views and use only those that see the ground point, or
  // report alpha 0 if none does.
  LightFieldOptions depth_options;
  depth_options.proxy = DepthProxy::kDepthMaps;
  const LightField depth_field(*sequence_, depth_options);
  const LightField plane_field(*sequence_, {});
  int seen = 0, unseen = 0, plane_wrong = 0;
  for (double gx = -13; gx <= 13; gx += 0.5) {
    const Eigen::Vector3d ground(gx, -9.5, 0);
    const Eigen::Vector3d origin(0.8 * gx, -7, kAltitude);
    const glc::Ray ray{origin, ground - origin};
    const Truth truth = TraceAnalytic(ray);
    ASSERT_FALSE(truth.plateau) << gx;
    const double clearance = BestClearance(*sequence_, ground);
    if (std::abs(clearance) < kMarginal) continue;  // on a silhouette
    const bool visible = clearance > 0;
    std::vector<scene::RaySample> depth(1), plane(1);
    depth_field.Sample(std::span(&ray, 1), depth);
    plane_field.Sample(std::span(&ray, 1), plane);
    if (!visible) {
      EXPECT_EQ(depth[0].alpha, 0.0f) << gx;
      ++unseen;
    } else {
      ASSERT_EQ(depth[0].alpha, 1.0f) << gx;
      EXPECT_LT((depth[0].rgb - truth.rgb).cwiseAbs().maxCoeff(), 0.03f) << gx;
      EXPECT_NEAR(depth[0].depth, truth.t, 1e-3 * truth.t);
      ++seen;
    }
    if (plane[0].alpha == 1 && (plane[0].rgb - truth.rgb).cwiseAbs().maxCoeff() > 0.1f) {
      ++plane_wrong;
    }
  }
  EXPECT_GT(seen, 4);
  EXPECT_GE(unseen, 4);
  EXPECT_GT(plane_wrong, 12);
}

// Scanline runs of rays affine in the pixel, as the tiler sends them: runs of
// several lengths that continue one another along each row, from a tilted
// pinhole, a pushbroom (origin moving with x) and a projective (weighted) map.
std::vector<render::RaySpan> TestSpans(int variant) {
  std::vector<render::RaySpan> spans;
  const int lengths[] = {5, 11, 30, 2, 18, 1, 29};
  for (int y = 0; y < 40; ++y) {
    double x = -0.5 * y;
    for (int length : lengths) {
      render::RaySpan span;
      span.world_ray.setZero();
      // direction = (0.004 (x - 60) + 0.0004 y, -0.004 (y - 20), -1)
      span.world_ray.block<3, 3>(3, 0) << 0.004, 0.0004, -0.24, 0, -0.004, 0.08, 0, 0, -1;
      span.world_ray.block<3, 3>(0, 0) << 0, 0, 1.3, 0, 0, -0.7, 0, 0, kAltitude;
      if (variant == 1) span.world_ray(0, 0) = 0.06;  // pushbroom: origin x moves
      if (variant == 2) span.denominator << 0.002, 0.001, 1;
      span.x = x;
      span.y = y;
      span.step = variant == 2 ? 0.5 : 1;
      span.count = length;
      x += length * span.step;
      spans.push_back(span);
    }
  }
  return spans;
}

// TestSpans' maps cut as the tiler cuts a mesh of 16-pixel cells (each split by
// its diagonal into two triangles, named and given their vertices): runs of one
// triangle along each row.
std::vector<render::RaySpan> TriangleSpans(int variant) {
  std::vector<render::RaySpan> spans;
  constexpr double kCell = 16;
  const render::RaySpan map = TestSpans(variant)[0];
  const double step = map.step;
  for (int y = 0; y < 40; ++y) {
    const int j = static_cast<int>(std::floor((y + 0.5) / kCell));
    const double fy = (y - (-0.5 + j * kCell)) / kCell;
    auto triangle_at = [&](double x) {
      const int i = static_cast<int>(std::floor((x + 0.5) / kCell));
      const double fx = (x - (-0.5 + i * kCell)) / kCell;
      return 2 * (j * 64 + i) + (fy <= fx ? 0 : 1);
    };
    for (double x = 0; x < 96;) {
      const int triangle = triangle_at(x);
      render::RaySpan span = map;
      span.x = x;
      span.y = y;
      span.count = 0;
      for (; x < 96 && triangle_at(x) == triangle; x += step) ++span.count;
      span.triangle = triangle;
      const int cell = triangle / 2, i = cell % 64;
      const double x0 = -0.5 + i * kCell, y0 = -0.5 + j * kCell;
      const double x1 = x0 + kCell, y1 = y0 + kCell;
      if (triangle % 2 == 0) {
        span.corners << x0, x1, x1, y0, y0, y1;
      } else {
        span.corners << x0, x1, x0, y0, y1, y1;
      }
      spans.push_back(span);
    }
  }
  return spans;
}

// TriangleSpans' cuts of view 4's own pixel rays (x = 0), shifted by (0.37,
// 0.21) pixels: every ray passes through that view's centre, so its march
// projects to one point (the depth spans' point reading in that view), and the
// plateau's rim crosses the triangles. With `beside` (metres) the rays start
// that far beside the centre: their marches are short segments, not points.
std::vector<render::RaySpan> CentreTriangleSpans(double beside = 0) {
  std::vector<render::RaySpan> spans = TriangleSpans(0);
  const calib::Camera camera = NadirCamera(0, 0);
  const double f = camera.intrinsics.fx;
  const double cx = camera.intrinsics.cx + 0.37, cy = camera.intrinsics.cy + 0.21;
  for (render::RaySpan& span : spans) {
    span.world_ray.setZero();
    span.world_ray.block<3, 1>(0, 2) << beside, 0, kAltitude;
    span.world_ray.block<3, 3>(3, 0) << 1 / f, 0, -cx / f, 0, -1 / f, cy / f, 0, 0, -1;
  }
  return spans;
}

// The rays of `spans` sampled twice: by SampleSpans and by Sample, ray by ray.
struct SpanAndRaySamples {
  std::vector<scene::RaySample> by_span, by_ray;
};

SpanAndRaySamples SampleBothWays(const LightField& field,
                                 const std::vector<render::RaySpan>& spans) {
  std::vector<glc::Ray> rays;
  for (const render::RaySpan& span : spans) {
    for (int i = 0; i < span.count; ++i) rays.push_back(span.Ray(i));
  }
  SpanAndRaySamples samples{std::vector<scene::RaySample>(rays.size()),
                            std::vector<scene::RaySample>(rays.size())};
  field.SampleSpans(spans, samples.by_span);
  field.Sample(rays, samples.by_ray);
  return samples;
}

// The largest colour difference between SampleSpans and Sample of the same rays
// (an alpha that differs counts as 1).
double MaxSpanDifference(const LightField& field, const std::vector<render::RaySpan>& spans,
                         int* seen = nullptr) {
  const auto [by_span, by_ray] = SampleBothWays(field, spans);
  double worst = 0;
  if (seen != nullptr) *seen = 0;
  for (size_t i = 0; i < by_ray.size(); ++i) {
    if (by_span[i].alpha != by_ray[i].alpha) return 1;
    worst = std::max(worst,
                     static_cast<double>((by_span[i].rgb - by_ray[i].rgb).cwiseAbs().maxCoeff()));
    if (seen != nullptr) *seen += by_ray[i].alpha > 0;
  }
  return worst;
}

// Where SampleSpans gives Sample's very bits: one view per ray with the plane
// (the bounds prove the view of every ray between two anchors), and the depth
// maps along runs without triangles (Select per ray; triangles: below).
TEST_F(LightFieldTest, SampleSpansEqualsSampleOfEveryRay) {
  for (DepthProxy proxy : {DepthProxy::kPlane, DepthProxy::kDepthMaps}) {
    for (int k : {1, 2, 3}) {
      if (proxy == DepthProxy::kPlane && k > 1) continue;  // interpolated weights: below
      const LightField field(*sequence_, OptionsFor(proxy, k));
      for (int variant = 0; variant < 3; ++variant) {
        if (proxy == DepthProxy::kDepthMaps && variant != 0) continue;  // (slow; same code)
        const auto [by_span, by_ray] = SampleBothWays(field, TestSpans(variant));
        int seen = 0;
        for (size_t i = 0; i < by_ray.size(); ++i) {
          ASSERT_EQ(by_span[i].alpha, by_ray[i].alpha) << i;
          ASSERT_EQ(by_span[i].depth, by_ray[i].depth) << i;
          for (int c = 0; c < 3; ++c) ASSERT_EQ(by_span[i].rgb[c], by_ray[i].rgb[c]) << i;
          seen += by_ray[i].alpha > 0;
        }
        EXPECT_GT(seen, static_cast<int>(by_ray.size()) / 2) << k << " " << variant;
      }
    }
  }
}

// How many of SampleSpansRgba's samples differ from the associated-alpha RGBA
// of SampleSpans' answers (bitwise), and how many of those answers are opaque.
struct RgbaComparison {
  int differences = 0, opaque = 0, total = 0;
};

RgbaComparison CompareRgba(const LightField& field, const std::vector<render::RaySpan>& spans) {
  size_t total = 0;
  for (const render::RaySpan& span : spans) total += span.count;
  std::vector<scene::RaySample> answers(total);
  field.SampleSpans(spans, answers);
  std::vector<float> rgba(4 * total, -7.0f);
  std::vector<float*> rows;
  for (size_t s = 0, offset = 0; s < spans.size(); offset += spans[s].count, ++s) {
    rows.push_back(rgba.data() + 4 * offset);
  }
  field.SampleSpansRgba(spans, rows);
  RgbaComparison result;
  result.total = static_cast<int>(total);
  for (size_t i = 0; i < total; ++i) {
    const scene::RaySample& a = answers[i];
    const float want[4] = {a.alpha * a.rgb.x(), a.alpha * a.rgb.y(), a.alpha * a.rgb.z(), a.alpha};
    bool same = true;
    for (int c = 0; c < 4; ++c) same = same && rgba[4 * i + c] == want[c];
    result.differences += same ? 0 : 1;
    result.opaque += a.alpha == 1;
  }
  return result;
}

// SampleSpansRgba (the tiler's supersampling-1 entry point, which writes a
// one-view plane triangle's samples straight into the row) gives the
// associated-alpha RGBA of SampleSpans' answers bit for bit, for every proxy
// and k, over whole triangles, runs without them, and triangles of rays
// through a view's centre (whose hits the depth maps' rows show in another
// order), also where that view's depth map is unknown in places, and just
// beside it (1 cm: rays whose marches are not points).
TEST_F(LightFieldTest, SampleSpansRgbaIsSampleSpansAsRgba) {
  for (DepthProxy proxy : {DepthProxy::kPlane, DepthProxy::kDepthMaps}) {
    for (int k : {1, 2}) {
      const LightField field(*sequence_, OptionsFor(proxy, k));
      for (const int kind : {0, 1, 2, 3}) {
        const std::vector<render::RaySpan> spans = kind == 0   ? TriangleSpans(1)
                                                   : kind == 1 ? TestSpans(0)
                                                   : kind == 2 ? CentreTriangleSpans()
                                                               : CentreTriangleSpans(0.01);
        const RgbaComparison rgba = CompareRgba(field, spans);
        EXPECT_EQ(rgba.differences, 0) << k << " " << kind;
        EXPECT_GT(rgba.opaque, rgba.total / 2) << k << " " << kind;
      }
    }
  }
  // Unknown depths (0) in a disc and at every 7th pixel of a row: there the
  // point's reading does not show the hit.
  const calib::Sequence holed = WriteSequence(*dir_ / "holed", {-4, 0, 4}, true, [](int x, int y) {
    return std::hypot(x - 40, y - 20) < 6 || (y == 30 && x % 7 == 0);
  });
  const LightField field(holed, OptionsFor(DepthProxy::kDepthMaps, 1));
  const RgbaComparison rgba = CompareRgba(field, CentreTriangleSpans());
  EXPECT_EQ(rgba.differences, 0);
  EXPECT_GT(rgba.opaque, rgba.total / 2);
}

// SampleSpansRgba counts the same samples as unseen as SampleSpans does and says
// whether every answer is opaque: spans with a row of rays up, away from every
// view (alpha 0), then the spans whose answers are all opaque.
TEST_F(LightFieldTest, SampleSpansRgbaCountsTheUnseenAndSaysIfAllAreOpaque) {
  for (DepthProxy proxy : {DepthProxy::kPlane, DepthProxy::kDepthMaps}) {
    for (int k : {1, 2}) {
      const LightField field(*sequence_, OptionsFor(proxy, k));
      std::vector<render::RaySpan> spans = TriangleSpans(1);
      render::RaySpan up = spans.front();
      up.world_ray(5, 2) = 1;
      up.y = 100;
      up.triangle = -1;
      spans.push_back(up);
      size_t total = 0;
      for (const render::RaySpan& span : spans) total += span.count;
      std::vector<scene::RaySample> answers(total);
      const int64_t before = field.Stats().unseen_rays;
      field.SampleSpans(spans, answers);
      const int64_t unseen = field.Stats().unseen_rays - before;
      int none = 0;
      for (const scene::RaySample& a : answers) none += a.alpha == 0;
      EXPECT_EQ(unseen, none) << k;
      EXPECT_GE(none, up.count) << k;
      std::vector<float> rgba(4 * total);
      std::vector<float*> rows;
      for (size_t s = 0, offset = 0; s < spans.size(); offset += spans[s].count, ++s) {
        rows.push_back(rgba.data() + 4 * offset);
      }
      EXPECT_FALSE(field.SampleSpansRgba(spans, rows)) << k;
      EXPECT_EQ(field.Stats().unseen_rays - before - unseen, unseen) << k;
      // The spans whose answers are all opaque.
      std::vector<render::RaySpan> seen_spans;
      for (size_t s = 0, offset = 0; s < spans.size(); offset += spans[s].count, ++s) {
        bool all = true;
        for (int i = 0; i < spans[s].count; ++i) all = all && answers[offset + i].alpha == 1;
        if (all) seen_spans.push_back(spans[s]);
      }
      ASSERT_GT(seen_spans.size(), spans.size() / 2);
      rows.clear();
      for (size_t s = 0, offset = 0; s < seen_spans.size(); offset += seen_spans[s].count, ++s) {
        rows.push_back(rgba.data() + 4 * offset);
      }
      EXPECT_TRUE(field.SampleSpansRgba(seen_spans, rows)) << k;
    }
  }
}

// The plane proxy's fast paths against Sample (the exact per-ray path): spans of
// whole triangles (views chosen at the vertices, each view's pixel from the
// triangle's rational map, weights interpolated) and, for k > 1, spans without
// triangles (weights interpolated between anchors 16 pixels apart). The
// tolerance docs/lightfield.md states: measured at most 0.0104 (2.7 levels of
// 8 bits; 0 for k = 1) on these tilted-pinhole, pushbroom and weighted maps.
// A real error is larger: a view fewer, or the plane 1 m off (40 m below the
// cameras), changes these smooth colours by more than twice the tolerance.
TEST_F(LightFieldTest, SampleSpansMatchSampleWithinTheTolerance) {
  constexpr double kTolerance = 0.012;
  for (int k : {1, 2, 3, 4}) {
    LightFieldOptions options;
    options.views = k;
    const LightField field(*sequence_, options);
    for (int variant = 0; variant < 3; ++variant) {
      int seen = 0;
      const double triangles = MaxSpanDifference(field, TriangleSpans(variant), &seen);
      EXPECT_LE(triangles, k == 1 ? 1e-6 : kTolerance) << k << " " << variant;
      EXPECT_GT(seen, 3000) << k << " " << variant;
      if (k > 1) {
        EXPECT_LE(MaxSpanDifference(field, TestSpans(variant)), kTolerance) << k;
      }
    }
  }
  // Controls: the exact path with one view more, or with the plane moved, differs
  // from the exact path by more than the tolerance.
  std::vector<glc::Ray> rays;
  for (const render::RaySpan& span : TriangleSpans(1)) {
    for (int i = 0; i < span.count; ++i) rays.push_back(span.Ray(i));
  }
  auto exact = [&](int k, double plane_z) {
    LightFieldOptions options;
    options.views = k;
    options.plane = glc::PlaneAtZ(plane_z);
    std::vector<scene::RaySample> out(rays.size());
    LightField(*sequence_, options).Sample(rays, out);
    return out;
  };
  auto max_difference = [](const std::vector<scene::RaySample>& a,
                           const std::vector<scene::RaySample>& b) {
    double worst = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      worst = std::max(worst, static_cast<double>((a[i].rgb - b[i].rgb).cwiseAbs().maxCoeff()));
    }
    return worst;
  };
  const std::vector<scene::RaySample> two = exact(2, 0);
  EXPECT_GT(max_difference(two, exact(1, 0)), 3 * kTolerance);
  EXPECT_GT(max_difference(two, exact(2, 1)), 2 * kTolerance);
}

// The depth-map proxy over whole triangles (depth_spans.cc) against Sample: the
// plateau's rim is a depth discontinuity and occludes the ground from some views,
// so samples there fall back to per-sample checks of the depth map or to Select.
// The tolerances docs/lightfield.md states: measured at most 2.9e-4 in colour (0
// for k = 1; k > 1 interpolates the vertices' weights) and 3.7e-6 of the depth
// on these tilted-pinhole, pushbroom and weighted maps; a view's own pixel rays
// (CentreTriangleSpans: the point reading) are held to the same bounds. A wrong
// surface is far larger: the plane proxy (the ground where the rays see the
// plateau) differs by more than 20 times the tolerance.
TEST_F(LightFieldTest, DepthSpansMatchSampleWithinTheTolerance) {
  constexpr double kTolerance = 1e-3, kDepthTolerance = 1e-4;
  auto compare = [](const std::vector<scene::RaySample>& a, const std::vector<scene::RaySample>& b,
                    double* rgb, double* depth) {
    *rgb = *depth = 0;
    int seen = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      if (a[i].alpha != b[i].alpha) {
        *rgb = *depth = std::numeric_limits<double>::infinity();
        continue;
      }
      if (b[i].alpha == 0) continue;
      ++seen;
      *rgb = std::max(*rgb, static_cast<double>((a[i].rgb - b[i].rgb).cwiseAbs().maxCoeff()));
      *depth = std::max(*depth, std::abs(static_cast<double>(a[i].depth) - b[i].depth) /
                                    static_cast<double>(b[i].depth));
    }
    return seen;
  };
  for (int k : {1, 2, 3, 4}) {
    LightFieldOptions options;
    options.views = k;
    options.proxy = DepthProxy::kDepthMaps;
    const LightField field(*sequence_, options);
    for (int variant = 0; variant < 4; ++variant) {
      const auto [by_span, by_ray] =
          SampleBothWays(field, variant < 3 ? TriangleSpans(variant) : CentreTriangleSpans());
      double rgb, depth;
      const int seen = compare(by_span, by_ray, &rgb, &depth);
      EXPECT_GT(seen, 3000) << k << " " << variant;
      EXPECT_LE(rgb, k == 1 ? 1e-6 : kTolerance) << k << " " << variant;
      EXPECT_LE(depth, kDepthTolerance) << k << " " << variant;
    }
  }
  // Control: the plane proxy's answer for the same rays.
  std::vector<glc::Ray> rays;
  for (const render::RaySpan& span : TriangleSpans(0)) {
    for (int i = 0; i < span.count; ++i) rays.push_back(span.Ray(i));
  }
  std::vector<scene::RaySample> depth_maps(rays.size()), plane(rays.size());
  LightFieldOptions options;
  options.proxy = DepthProxy::kDepthMaps;
  LightField(*sequence_, options).Sample(rays, depth_maps);
  LightField(*sequence_, {}).Sample(rays, plane);
  double rgb, depth;
  compare(plane, depth_maps, &rgb, &depth);
  EXPECT_GT(rgb, 20 * kTolerance);
  EXPECT_GT(depth, 30 * kDepthTolerance);
}

// The depth-map proxy's triangle plans do not depend on how the tiler cuts runs
// and calls (tiles, strips): runs cut in two and the rows sent in two calls give
// the same bits.
TEST_F(LightFieldTest, DepthSpansDoNotDependOnTheCuts) {
  for (int k : {1, 2}) {
    LightFieldOptions options;
    options.views = k;
    options.proxy = DepthProxy::kDepthMaps;
    const LightField field(*sequence_, options);
    const std::vector<render::RaySpan> whole = TriangleSpans(1);
    std::vector<render::RaySpan> cut;
    for (const render::RaySpan& span : whole) {
      render::RaySpan first = span, second = span;
      first.count = span.count / 2;
      second.count = span.count - first.count;
      second.x = span.x + first.count * span.step;
      if (first.count > 0) cut.push_back(first);
      cut.push_back(second);
    }
    std::vector<scene::RaySample> a(3840), b(3840);
    field.SampleSpans(whole, a);
    const size_t half = cut.size() / 2;
    size_t first_samples = 0;
    for (size_t s = 0; s < half; ++s) first_samples += cut[s].count;
    field.SampleSpans(std::span(cut).first(half), std::span(b).first(first_samples));
    field.SampleSpans(std::span(cut).subspan(half), std::span(b).subspan(first_samples));
    for (size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i].alpha, b[i].alpha) << i;
      ASSERT_EQ(a[i].depth, b[i].depth) << i;
      for (int c = 0; c < 3; ++c) ASSERT_EQ(a[i].rgb[c], b[i].rgb[c]) << i;
    }
  }
}

// The depth-map triangle plans read their vertices' selections from the
// render's vertex table (lightfield/vertex_table.h): the same bits whether the
// table is empty, holds the vertices from an earlier call, is cleared between
// calls (BeginRender), or is filled by two threads at once with the triangles in
// opposite orders (and the plane proxy's plans, which select their vertices
// each time, alike).
TEST_F(LightFieldTest, TriangleSpansDoNotDependOnTheVertexTable) {
  auto expect_equal = [](const std::vector<scene::RaySample>& a,
                         const std::vector<scene::RaySample>& b, const std::string& what) {
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i].alpha, b[i].alpha) << what << " " << i;
      ASSERT_EQ(a[i].depth, b[i].depth) << what << " " << i;
      for (int c = 0; c < 3; ++c) ASSERT_EQ(a[i].rgb[c], b[i].rgb[c]) << what << " " << i;
    }
  };
  for (DepthProxy proxy : {DepthProxy::kPlane, DepthProxy::kDepthMaps}) {
    for (int k : {1, 2}) {
      LightFieldOptions options;
      options.views = k;
      options.proxy = proxy;
      const std::vector<render::RaySpan> spans = TriangleSpans(1);
      size_t total = 0;
      for (const render::RaySpan& span : spans) total += span.count;
      // Each span in its own call, in the given order or reversed.
      auto one_by_one = [&](const LightField& field, bool reversed) {
        std::vector<scene::RaySample> out(total);
        std::vector<size_t> offsets;
        for (size_t s = 0, offset = 0; s < spans.size(); offset += spans[s++].count) {
          offsets.push_back(offset);
        }
        for (size_t n = 0; n < spans.size(); ++n) {
          const size_t s = reversed ? spans.size() - 1 - n : n;
          field.SampleSpans(std::span(spans).subspan(s, 1),
                            std::span(out).subspan(offsets[s], spans[s].count));
        }
        return out;
      };
      const LightField fresh(*sequence_, options);
      std::vector<scene::RaySample> first(total), warm(total), cleared(total);
      fresh.SampleSpans(spans, first);
      fresh.SampleSpans(spans, warm);
      fresh.BeginRender();
      fresh.SampleSpans(spans, cleared);
      const std::string what = std::to_string(static_cast<int>(proxy)) + " " + std::to_string(k);
      expect_equal(first, warm, what + " warm");
      expect_equal(first, cleared, what + " cleared");
      const LightField shared(*sequence_, options);
      std::vector<scene::RaySample> forward, backward;
      std::thread other([&] { backward = one_by_one(shared, true); });
      forward = one_by_one(shared, false);
      other.join();
      expect_equal(first, forward, what + " forward");
      expect_equal(first, backward, what + " backward");
    }
  }
}

TEST_F(LightFieldTest, NoViewSeesTheRayGivesAlphaZero) {
  for (DepthProxy proxy : {DepthProxy::kPlane, DepthProxy::kDepthMaps}) {
    LightFieldOptions options;
    options.proxy = proxy;
    const LightField field(*sequence_, options);
    const std::vector<glc::Ray> rays = {{{500, 500, 40}, {0, 0, -1}},  // far away from every view
                                        {{0, 0, 40}, {0, 0, 1}},       // upwards
                                        {{0, 0, 40}, {0, 0, 0}}};      // no direction
    std::vector<scene::RaySample> out(rays.size());
    field.Sample(rays, out);
    for (const auto& s : out) {
      EXPECT_EQ(s.alpha, 0.0f);
      EXPECT_EQ(s.depth, 0.0f);
    }
  }
}

TEST(LightFieldCacheTest, MemoryStaysWithinTheBudgetWithManyViews) {
  const fs::path dir =
      fs::temp_directory_path() / ("rayspace_lf_cache_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  std::vector<double> xs;
  for (int i = 0; i < 40; ++i) xs.push_back(-40 + 2 * i);
  const calib::Sequence sequence = WriteSequence(dir, xs);
  const size_t block = 96 * 72 * 3;  // one decoded colour image
  for (DepthProxy proxy : {DepthProxy::kPlane, DepthProxy::kDepthMaps}) {
    LightFieldOptions small;
    small.proxy = proxy;
    small.cache_bytes = 5 * block;
    LightFieldOptions large = small;
    large.cache_bytes = size_t{1} << 30;
    const LightField bounded(sequence, small);
    const LightField unbounded(sequence, large);
    // Two sweeps along the path, one batch per view.
    for (int sweep = 0; sweep < 2; ++sweep) {
      for (size_t v = 0; v < sequence.views.size(); ++v) {
        std::vector<glc::Ray> rays;
        for (int y = 5; y < 72; y += 16) {
          for (int x = 5; x < 96; x += 16) {
            rays.push_back(calib::PixelToRay(NadirCamera(xs[v] + 0.7, 0.4), Eigen::Vector2d(x, y)));
          }
        }
        std::vector<scene::RaySample> a(rays.size()), b(rays.size());
        bounded.Sample(rays, a);
        unbounded.Sample(rays, b);
        for (size_t i = 0; i < rays.size(); ++i) {
          ASSERT_EQ(a[i].alpha, b[i].alpha);
          ASSERT_EQ(a[i].rgb, b[i].rgb) << "results must not depend on the cache";
        }
      }
    }
    const LightFieldStats stats = bounded.Stats();
    // A batch pins at most the colour and depth blocks of the views it uses
    // (k + 2 = 4 candidates): the budget may be exceeded by those only.
    const size_t depth_block = 96 * 72 * sizeof(float);
    EXPECT_LE(stats.peak_resident_bytes, small.cache_bytes + 4 * (block + depth_block));
    EXPECT_GT(stats.loads, static_cast<int64_t>(sequence.views.size()))
        << "the second sweep must reload evicted views";
    const LightFieldStats all = unbounded.Stats();
    EXPECT_GT(all.peak_resident_bytes, 20 * block);
  }
  fs::remove_all(dir);
}

// Many LightFields created, used from TBB worker threads and destroyed in one
// process, over and over (as `rayspace trade`, `animate`, a test binary or an
// embedding program does): every read succeeds and every round gives the same
// samples. A tiny cache budget makes every batch evict and re-decode views, so
// the same files are decoded concurrently by several threads.
TEST_F(LightFieldTest, ManyLightFieldsUsedFromWorkerThreadsReadEveryImage) {
  std::vector<glc::Ray> rays;
  for (size_t v = 0; v < sequence_->views.size(); ++v) {
    const calib::Camera& camera = sequence_->views[v].camera;
    for (int y = 5; y < camera.height; y += 17) {
      for (int x = 4; x < camera.width; x += 13) {
        rays.push_back(calib::PixelToRay(camera, Eigen::Vector2d(x, y)));
      }
    }
  }
  constexpr int kBatch = 8;
  const int batches = static_cast<int>((rays.size() + kBatch - 1) / kBatch);
  std::vector<scene::RaySample> reference[2];  // per proxy, from its first round
  for (int round = 0; round < 24; ++round) {
    LightFieldOptions options;
    options.views = 2;
    options.proxy = round % 2 == 0 ? DepthProxy::kPlane : DepthProxy::kDepthMaps;
    options.cache_bytes = 1;  // evict everything not pinned by a running batch
    std::vector<scene::RaySample> out(rays.size());
    {
      const LightField field(*sequence_, options);
      tbb::parallel_for(0, batches, [&](int b) {
        const size_t begin = static_cast<size_t>(b) * kBatch;
        const size_t count = std::min<size_t>(kBatch, rays.size() - begin);
        field.Sample(std::span(rays).subspan(begin, count), std::span(out).subspan(begin, count));
      });
    }
    std::vector<scene::RaySample>& expected = reference[round % 2];
    if (expected.empty()) expected = out;
    for (size_t i = 0; i < out.size(); ++i) {
      ASSERT_EQ(out[i].alpha, 1.0f) << "round " << round << " ray " << i;
      ASSERT_TRUE(out[i].rgb == expected[i].rgb) << "round " << round << " ray " << i;
    }
  }
}

TEST_F(LightFieldTest, AnUndecodableImageSaysWhy) {
  calib::Sequence broken = *sequence_;
  const fs::path path = *dir_ / "truncated.png";
  {
    std::ifstream in(sequence_->views[4].image, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  }
  broken.views[4].image = path;
  const LightField field(broken, {});
  const calib::Camera& camera = broken.views[4].camera;
  std::vector<Eigen::Vector2d> pixels = {{camera.width / 2.0, camera.height / 2.0}};
  std::vector<scene::RaySample> out(1);
  try {
    field.SampleView(4, pixels, out);
    FAIL() << "a truncated PNG was read";
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("truncated.png"), std::string::npos) << message;
    EXPECT_NE(message.find("views[4].image"), std::string::npos) << message;
    // OpenImageIO's own reason follows "cannot ... image (".
    EXPECT_NE(message.find("image ("), std::string::npos) << message;
  }
}

// Estimated depth maps are incomplete: where no view's map knows the depth, the
// plane answers (plane_fallback), exactly as the plane proxy would, and the
// rays are counted; without the fallback those rays see nothing.
TEST_F(LightFieldTest, PlaneFallbackAnswersWhereNoDepthIsKnown) {
  // Estimated maps that know nothing (depth and confidence 0 everywhere): their 0
  // is "unknown", so no ray is answered at infinity either.
  calib::Sequence unknown = *sequence_;
  const fs::path folder = *dir_ / "unknown_depth";
  fs::create_directories(folder);
  for (auto& view : unknown.views) {
    const cv::Mat zeros = cv::Mat::zeros(view.camera.height, view.camera.width, CV_32FC1);
    view.depth = folder / (view.id + ".exr");
    view.confidence = folder / (view.id + "_confidence.exr");
    io::WriteImage(*view.depth, zeros, io::PixelType::kFloat);
    io::WriteImage(*view.confidence, zeros, io::PixelType::kFloat);
  }
  std::vector<glc::Ray> rays;
  const calib::Camera& camera = unknown.views[4].camera;
  for (int y = 2; y < camera.height; y += 9) {
    for (int x = 3; x < camera.width; x += 11) {
      rays.push_back(calib::PixelToRay(camera, Eigen::Vector2d(x + 0.3, y + 0.6)));
    }
  }
  LightFieldOptions plane;
  plane.proxy = DepthProxy::kPlane;
  std::vector<scene::RaySample> expected(rays.size());
  LightField(unknown, plane).Sample(rays, expected);

  LightFieldOptions depth = plane;
  depth.proxy = DepthProxy::kDepthMaps;
  std::vector<scene::RaySample> none(rays.size());
  const LightField without(unknown, depth);
  without.Sample(rays, none);
  for (const auto& sample : none) EXPECT_EQ(sample.alpha, 0.0f);
  EXPECT_EQ(without.Stats().unseen_rays, static_cast<int64_t>(rays.size()));
  EXPECT_EQ(without.Stats().plane_fallbacks, 0);
  EXPECT_EQ(without.Stats().infinity_rays, 0);

  depth.plane_fallback = true;
  std::vector<scene::RaySample> out(rays.size());
  const LightField with(unknown, depth);
  with.Sample(rays, out);
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_EQ(out[i].alpha, 1.0f) << i;
    EXPECT_TRUE(out[i].rgb == expected[i].rgb) << i;
    EXPECT_EQ(out[i].depth, expected[i].depth) << i;
  }
  EXPECT_EQ(with.Stats().plane_fallbacks, static_cast<int64_t>(rays.size()));
  EXPECT_EQ(with.Stats().unseen_rays, 0);
}

// The rays from `camera`'s centre through pixel + (0.25, 0.5), every `step`
// pixels, that meet the plateau at a point `keep` accepts, and their truths.
template <typename Keep>
void PlateauRays(const calib::Camera& camera, int step, Keep keep, std::vector<glc::Ray>& rays,
                 std::vector<Truth>& truths) {
  for (int y = 0; y < camera.height; y += step) {
    for (int x = 0; x < camera.width; x += step) {
      const glc::Ray ray = calib::PixelToRay(camera, Eigen::Vector2d(x + 0.25, y + 0.5));
      const Truth truth = TraceAnalytic(ray);
      if (!truth.plateau || !keep(Eigen::Vector3d(ray.origin + truth.t * ray.direction))) continue;
      rays.push_back(ray);
      truths.push_back(truth);
    }
  }
}

// Estimated maps with a hole that every view shares (the same patch of the
// plateau unknown in all of them): filled at decode from the plateau around it,
// the rays through the hole meet the plateau; without the fill they march
// through the hole to a wrong surface, or meet nothing and the plane z = 0
// answers them.
TEST_F(LightFieldTest, EstimatedMapsHaveTheirHolesFilledAtDecode) {
  const Eigen::Vector2d centre(2, 1);  // on the plateau
  constexpr double kRadius = 2;
  calib::Sequence holed = *sequence_;
  const fs::path folder = *dir_ / "holed_depth";
  fs::create_directories(folder);
  for (auto& view : holed.views) {
    cv::Mat depth = io::ReadImage(*view.depth, io::PixelType::kFloat);
    cv::Mat confidence(depth.size(), CV_32FC1, cv::Scalar(1.0f));
    for (int y = 0; y < depth.rows; ++y) {
      for (int x = 0; x < depth.cols; ++x) {
        const Truth truth = TraceAnalytic(calib::PixelToRay(view.camera, Eigen::Vector2d(x, y)));
        const glc::Ray ray = calib::PixelToRay(view.camera, Eigen::Vector2d(x, y));
        const Eigen::Vector3d p = ray.origin + truth.t * ray.direction;
        if (truth.plateau && (p.head<2>() - centre).norm() < kRadius) {
          depth.at<float>(y, x) = 0;
          confidence.at<float>(y, x) = 0;
        }
      }
    }
    view.depth = folder / (view.id + ".exr");
    view.confidence = folder / (view.id + "_confidence.exr");
    io::WriteImage(*view.depth, depth, io::PixelType::kFloat);
    io::WriteImage(*view.confidence, confidence, io::PixelType::kFloat);
  }
  // Rays from the middle view's centre into the hole.
  const calib::Camera& camera = holed.views[4].camera;
  std::vector<glc::Ray> rays;
  std::vector<Truth> truths;
  PlateauRays(
      camera, 1,
      [&](const Eigen::Vector3d& p) { return (p.head<2>() - centre).norm() <= 0.5 * kRadius; },
      rays, truths);
  ASSERT_GT(rays.size(), 10u);
  LightFieldOptions options;
  options.proxy = DepthProxy::kDepthMaps;
  options.plane_fallback = true;
  std::vector<scene::RaySample> out(rays.size());
  const LightField filled(holed, options);
  filled.Sample(rays, out);
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_EQ(out[i].alpha, 1.0f) << i;
    EXPECT_NEAR(out[i].depth, truths[i].t, 1e-3 * truths[i].t) << i;
    EXPECT_LT((out[i].rgb - truths[i].rgb).cwiseAbs().maxCoeff(), 0.05f) << i;
  }
  EXPECT_EQ(filled.Stats().plane_fallbacks, 0);
  EXPECT_GT(filled.Stats().filled_depth_pixels, 0);

  options.fill_depth_holes = false;
  const LightField unfilled(holed, options);
  unfilled.Sample(rays, out);
  EXPECT_EQ(unfilled.Stats().filled_depth_pixels, 0);
  EXPECT_GT(unfilled.Stats().plane_fallbacks, 0);
  for (size_t i = 0; i < rays.size(); ++i) {
    // The plane 15 m below, or a surface behind the hole that a farther view sees.
    EXPECT_GT(std::abs(out[i].depth - truths[i].t), 1.0) << i;
  }
  // Exact maps (no confidence map) are never filled.
  LightFieldOptions exact;
  exact.proxy = DepthProxy::kDepthMaps;
  const LightField field(*sequence_, exact);
  field.Sample(rays, out);
  EXPECT_EQ(field.Stats().filled_depth_pixels, 0);
}

// Estimated maps are wrong in places: here the middle view's map puts the
// plateau 20 % too far (as a periodic texture matched one period off would). For
// rays from that view's centre it is the best view, and the nearest-hit rule
// (consensus_views 0) takes its hit: the others are only searched near it, find
// nothing there, and the ray's depth is the wrong one. The consensus of the best
// views outvotes it: the ray meets the plateau where the other views see it.
TEST_F(LightFieldTest, EstimatedMapsTakeTheHitTheViewsAgreeOn) {
  calib::Sequence estimated = *sequence_;
  const fs::path folder = *dir_ / "one_wrong_depth";
  fs::create_directories(folder);
  for (size_t v = 0; v < estimated.views.size(); ++v) {
    calib::View& view = estimated.views[v];
    cv::Mat depth = io::ReadImage(*view.depth, io::PixelType::kFloat);
    if (v == 4) {
      for (int y = 0; y < depth.rows; ++y) {
        for (int x = 0; x < depth.cols; ++x) {
          if (TraceAnalytic(calib::PixelToRay(view.camera, Eigen::Vector2d(x, y))).plateau) {
            depth.at<float>(y, x) *= 1.2f;
          }
        }
      }
    }
    view.depth = folder / (view.id + ".exr");
    view.confidence = folder / (view.id + "_confidence.exr");
    io::WriteImage(*view.depth, depth, io::PixelType::kFloat);
    io::WriteImage(*view.confidence, cv::Mat(depth.size(), CV_32FC1, cv::Scalar(1.0f)),
                   io::PixelType::kFloat);
  }
  // Rays from the middle view's centre to the plateau, away from its edge.
  const calib::Camera& camera = estimated.views[4].camera;
  std::vector<glc::Ray> rays;
  std::vector<Truth> truths;
  PlateauRays(
      camera, 3,
      [](const Eigen::Vector3d& p) {
        return p.head<2>().cwiseAbs().maxCoeff() <= kPlateauHalf - 2;
      },
      rays, truths);
  ASSERT_GT(rays.size(), 50u);
  LightFieldOptions options;
  options.proxy = DepthProxy::kDepthMaps;
  options.plane_fallback = true;
  std::vector<scene::RaySample> out(rays.size());
  LightField(estimated, options).Sample(rays, out);
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_EQ(out[i].alpha, 1.0f) << i;
    EXPECT_NEAR(out[i].depth, truths[i].t, 1e-3 * truths[i].t) << i;
    EXPECT_LT((out[i].rgb - truths[i].rgb).cwiseAbs().maxCoeff(), 0.05f) << i;
  }
  options.consensus_views = 0;
  LightField(estimated, options).Sample(rays, out);
  for (size_t i = 0; i < rays.size(); ++i) {
    EXPECT_GT(std::abs(out[i].depth - truths[i].t), 0.1 * truths[i].t) << i;
  }
}

// Rays that meet no surface see what lies at infinity in their direction. Five
// cameras on the y axis look along +x at an empty world whose background colour
// is a smooth function of the direction (SkyRgb); exact depth maps are 0 (no
// surface) except, in the middle view, a small square 5 m ahead in the direction
// kOccludedDirection (an object the test ray passes beside).
Eigen::Vector3f SkyRgb(const Eigen::Vector3d& direction) {
  const Eigen::Vector3d d = direction.normalized();
  return {static_cast<float>(0.5 + 0.45 * d.y()), static_cast<float>(0.5 + 0.45 * d.z()), 0.3f};
}
const Eigen::Vector3d kOccludedDirection(1, 0.1, -0.05);
constexpr int kOccluderView = 2;
constexpr float kOccluderDepth = 5;

// Camera at (0, y, 0) looking along world +x (camera x = world -y, y = -z).
calib::Camera HorizonCamera(double y) {
  Eigen::Matrix3d axes;
  axes << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // columns: camera x, y, z in the world
  return test_support::PinholeCamera(64, 48, 50,
                                     test_support::CameraPose(axes, Eigen::Vector3d(0, y, 0)));
}

// The pixel of the point at infinity in world direction d (hand-worked K R d).
Eigen::Vector2d InfinityPixel(const calib::Camera& camera, const Eigen::Vector3d& d) {
  const Eigen::Vector3d c = camera.world_from_cam.linear().transpose() * d;
  return {50 * c.x() / c.z() + 31.5, 50 * c.y() / c.z() + 23.5};
}

calib::Sequence WriteHorizonSequence(const fs::path& dir, bool occluder) {
  fs::create_directories(dir);
  calib::Sequence sequence;
  for (int i = 0; i < 5; ++i) {
    calib::View view;
    view.id = std::to_string(i);
    view.camera = HorizonCamera(i - 2.0);
    cv::Mat rgb(view.camera.height, view.camera.width, CV_32FC3);
    cv::Mat depth = cv::Mat::zeros(view.camera.height, view.camera.width, CV_32FC1);
    const Eigen::Vector2d centre = InfinityPixel(view.camera, kOccludedDirection);
    for (int y = 0; y < view.camera.height; ++y) {
      for (int x = 0; x < view.camera.width; ++x) {
        const Eigen::Vector3f sky =
            SkyRgb(calib::PixelToRay(view.camera, Eigen::Vector2d(x, y)).direction);
        rgb.at<cv::Vec3f>(y, x) = cv::Vec3f(sky.x(), sky.y(), sky.z());
        if (occluder && i == kOccluderView && std::abs(x - centre.x()) <= 2 &&
            std::abs(y - centre.y()) <= 2) {
          rgb.at<cv::Vec3f>(y, x) = cv::Vec3f(1, 0, 0);
          depth.at<float>(y, x) = kOccluderDepth;
        }
      }
    }
    view.image = dir / (view.id + ".png");
    view.depth = dir / (view.id + ".exr");
    io::WriteImage(view.image, rgb, io::PixelType::kUint8);
    io::WriteImage(*view.depth, depth, io::PixelType::kFloat);
    sequence.views.push_back(view);
  }
  return sequence;
}

TEST_F(LightFieldTest, RaysThatMeetNoSurfaceSeeTheBackgroundAtInfinity) {
  const calib::Sequence empty = WriteHorizonSequence(*dir_ / "horizon_empty", false);
  const calib::Sequence occluded = WriteHorizonSequence(*dir_ / "horizon_occluded", true);
  LightFieldOptions options;
  options.proxy = DepthProxy::kDepthMaps;
  options.views = 2;
  // The ray passes 0.35 m from the middle view's centre (y = 0.25 + 0.1 at x = 0)
  // and 0.4 m beside the occluder (3.5 px off its 5 x 5 px square at 5 m): it
  // meets nothing. Views by distance from its line: 2 (0.35 m), 3 (0.65 m), 1.
  const glc::Ray ray{Eigen::Vector3d(-1, 0.25, 0.1), 3.0 * kOccludedDirection};  // not unit
  const Eigen::Vector3f sky = SkyRgb(kOccludedDirection);
  // 8-bit sources, bilinear over a smooth colour: within a level or two.
  constexpr float kColourTolerance = 0.01f;
  {
    const LightField field(empty, options);
    const auto selected = field.SelectViews(ray);
    ASSERT_EQ(selected.size(), 2u);
    EXPECT_EQ(selected[0].view, 2);
    EXPECT_EQ(selected[1].view, 3);
    EXPECT_GT(selected[0].weight, selected[1].weight);
    EXPECT_NEAR(selected[0].weight + selected[1].weight, 1.0, 1e-12);
    for (const auto& s : selected) {
      EXPECT_EQ(s.t, 0.0);
      const Eigen::Vector2d expected = InfinityPixel(empty.views[s.view].camera, ray.direction);
      EXPECT_LT((s.pixel - expected).norm(), 1e-9) << s.view;
    }
    std::vector<scene::RaySample> out(1);
    field.Sample(std::span(&ray, 1), out);
    EXPECT_EQ(out[0].alpha, 1.0f);
    EXPECT_EQ(out[0].depth, 0.0f);
    EXPECT_LT((out[0].rgb - sky).cwiseAbs().maxCoeff(), kColourTolerance);
    EXPECT_EQ(field.Stats().infinity_rays, 1);
    EXPECT_EQ(field.Stats().unseen_rays, 0);
  }
  {
    // The middle view sees the occluder where the ray's point at infinity is:
    // not a sample of the background, so the next two views answer.
    const LightField field(occluded, options);
    const auto selected = field.SelectViews(ray);
    ASSERT_EQ(selected.size(), 2u);
    EXPECT_EQ(selected[0].view, 3);
    EXPECT_EQ(selected[1].view, 1);
    std::vector<scene::RaySample> out(1);
    field.Sample(std::span(&ray, 1), out);
    EXPECT_EQ(out[0].alpha, 1.0f);
    EXPECT_LT((out[0].rgb - sky).cwiseAbs().maxCoeff(), kColourTolerance);
    // A ray that does hit the occluder (from the middle view's centre) takes its colour.
    const glc::Ray hit{Eigen::Vector3d(0, 0, 0), kOccludedDirection};
    field.Sample(std::span(&hit, 1), out);
    EXPECT_EQ(out[0].alpha, 1.0f);
    EXPECT_GT(out[0].depth, 0.0f);
    EXPECT_GT(out[0].rgb.x(), 0.9f);
    EXPECT_LT(out[0].rgb.y(), 0.1f);
  }
  {
    // Backwards (no view looks that way): nothing at infinity is seen.
    const LightField field(empty, options);
    const glc::Ray back{Eigen::Vector3d(-1, 0.25, 0.1), -kOccludedDirection};
    std::vector<scene::RaySample> out(1);
    field.Sample(std::span(&back, 1), out);
    EXPECT_EQ(out[0].alpha, 0.0f);
    EXPECT_EQ(field.Stats().unseen_rays, 1);
    EXPECT_EQ(field.Stats().infinity_rays, 0);
  }
  {
    // Estimated maps (a confidence map per view): 0 means unknown, not nothing.
    calib::Sequence estimated = empty;
    for (auto& view : estimated.views) view.confidence = *view.depth;
    const LightField field(estimated, options);
    EXPECT_TRUE(field.SelectViews(ray).empty());
    std::vector<scene::RaySample> out(1);
    field.Sample(std::span(&ray, 1), out);
    EXPECT_EQ(out[0].alpha, 0.0f);
    EXPECT_EQ(field.Stats().infinity_rays, 0);
  }
}

TEST_F(LightFieldTest, TheAnswerAtInfinityIsTheSameForAnyBatchingAndThreads) {
  const calib::Sequence occluded = WriteHorizonSequence(*dir_ / "horizon_threads", true);
  std::vector<glc::Ray> rays;
  for (int i = 0; i < 400; ++i) {
    const double a = 0.37 * i, b = 0.61 * i;
    rays.push_back({Eigen::Vector3d(-1 + 0.5 * std::sin(a), 1.5 * std::cos(b), 0.3 * std::sin(b)),
                    Eigen::Vector3d(1, 0.45 * std::sin(1.3 * a), 0.35 * std::cos(0.7 * b))});
  }
  for (int k : {1, 3}) {
    LightFieldOptions options;
    options.proxy = DepthProxy::kDepthMaps;
    options.views = k;
    const LightField serial(occluded, options);
    std::vector<scene::RaySample> expected(rays.size());
    serial.Sample(rays, expected);
    const int64_t infinity_rays = serial.Stats().infinity_rays;
    EXPECT_GT(infinity_rays, 300) << k;
    int red = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      if (expected[i].depth > 0) continue;
      // Answered at infinity: the sky, never the occluder's red.
      ASSERT_EQ(expected[i].alpha, 1.0f) << i;
      red += expected[i].rgb.x() > 0.9f ? 1 : 0;
      EXPECT_LT((expected[i].rgb - SkyRgb(rays[i].direction)).cwiseAbs().maxCoeff(), 0.01f) << i;
    }
    EXPECT_EQ(red, 0);
    for (int batch : {1, 7, 64}) {
      options.cache_bytes = 1;  // evict everything not pinned
      const LightField parallel(occluded, options);
      std::vector<scene::RaySample> out(rays.size());
      const int batches = static_cast<int>((rays.size() + batch - 1) / batch);
      tbb::parallel_for(0, batches, [&](int b) {
        const size_t begin = static_cast<size_t>(b) * batch;
        const size_t count = std::min<size_t>(batch, rays.size() - begin);
        parallel.Sample(std::span(rays).subspan(begin, count),
                        std::span(out).subspan(begin, count));
      });
      for (size_t i = 0; i < rays.size(); ++i) {
        ASSERT_TRUE(out[i].rgb == expected[i].rgb && out[i].alpha == expected[i].alpha &&
                    out[i].depth == expected[i].depth)
            << "k " << k << " batch " << batch << " ray " << i;
      }
      EXPECT_EQ(parallel.Stats().infinity_rays, infinity_rays);
    }
  }
}

TEST_F(LightFieldTest, BadInputsAreInputErrors) {
  auto expect_error = [](const calib::Sequence& sequence, const LightFieldOptions& options,
                         const std::string& fragment) {
    try {
      LightField field(sequence, options);
      FAIL() << "expected an InputError containing " << fragment;
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos) << error.what();
    }
  };
  expect_error(calib::Sequence{}, {}, "no views");
  LightFieldOptions zero_views;
  zero_views.views = 0;
  expect_error(*sequence_, zero_views, "views");
  LightFieldOptions zero_cache;
  zero_cache.cache_bytes = 0;
  expect_error(*sequence_, zero_cache, "cache_bytes");
  LightFieldOptions nan_plane;
  nan_plane.plane.point.z() = std::nan("");
  expect_error(*sequence_, nan_plane, "plane");
  LightFieldOptions zero_normal;
  zero_normal.plane.normal.setZero();
  expect_error(*sequence_, zero_normal, "plane.normal");
  for (int bad : {-1, 17}) {
    LightFieldOptions consensus;
    consensus.consensus_views = bad;
    expect_error(*sequence_, consensus, "consensus_views");
  }
  for (double bad : {0.0, 1.0, std::nan("")}) {
    LightFieldOptions tolerance;
    tolerance.consensus_tolerance = bad;
    expect_error(*sequence_, tolerance, "consensus_tolerance");
  }

  calib::Sequence no_depth = *sequence_;
  no_depth.views[3].depth.reset();
  LightFieldOptions depth_maps;
  depth_maps.proxy = DepthProxy::kDepthMaps;
  expect_error(no_depth, depth_maps, "views[3].depth");
  EXPECT_NO_THROW(LightField(no_depth, {}));  // the plane proxy needs no depth

  calib::Sequence missing = *sequence_;
  missing.views[1].image = *dir_ / "seq" / "images" / "nope.png";
  expect_error(missing, {}, "nope.png");

  calib::Sequence wrong_size = *sequence_;
  wrong_size.views[2].camera.width = 100;
  expect_error(wrong_size, {}, "2.png");

  calib::Sequence bad_camera = *sequence_;
  bad_camera.views[0].camera.intrinsics.fx = -1;
  EXPECT_THROW(LightField(bad_camera, {}), InputError);
}

}  // namespace
}  // namespace rayspace::lightfield

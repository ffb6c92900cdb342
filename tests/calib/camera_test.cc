#include "calib/camera.h"

#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "base/error.h"
#include "tests/calib/test_util.h"

namespace rayspace::calib {
namespace {

// Pixel round trips (pixel -> ray -> pixel): Newton stops at 1e-12 normalised
// units, i.e. ~1e-9 px at f ~ 800 px; 1e-7 px leaves room for rounding.
constexpr double kRoundTripPx = 1e-7;

Camera MakeCamera(std::vector<double> distortion, double skew = 0) {
  Camera camera;
  camera.width = 640;
  camera.height = 480;
  camera.intrinsics = {530.0, 525.0, 322.0, 241.0, skew, std::move(distortion)};
  std::mt19937 rng(7);
  camera.world_from_cam.linear() = testing::RandomRotation(rng);
  camera.world_from_cam.translation() = Eigen::Vector3d(1.5, -2.0, 30.0);
  return camera;
}

struct Model {
  const char* name;
  std::vector<double> distortion;
  double skew;
};

// Every model OpenCV's order allows: none, k1 k2 p1 p2, + k3, + rational k4 k5 k6,
// with coefficients of the size real lenses have (the k's of OpenCV's left01..14
// calibration, a few tenths).
const std::vector<Model>& Models() {
  static const std::vector<Model> models = {
      {"pinhole", {}, 0.0},
      {"pinhole_skew", {}, 3.0},
      {"k1k2p1p2", {-0.28, 0.07, 0.0012, -0.0008}, 0.0},
      {"k1k2p1p2k3", {-0.28, 0.07, 0.0012, -0.0008, 0.02}, 0.0},
      {"rational", {0.4, -0.1, 0.001, 0.002, 0.01, 0.7, -0.05, 0.02}, 0.0},
      {"rational_skew", {0.4, -0.1, 0.001, 0.002, 0.01, 0.7, -0.05, 0.02}, 2.0},
      {"barrel_strong", {-0.45, 0.2, 0, 0, -0.04}, 0.0},
  };
  return models;
}

TEST(Camera, HandWorkedProjection) {
  Camera camera;
  camera.width = 640;
  camera.height = 480;
  camera.intrinsics = {500, 400, 319.5, 239.5, 0, {}};
  // Identity pose: camera frame = world frame. (1, 2, 10) -> x = 0.1, y = 0.2.
  const auto pixel = ProjectToPixel(camera, Eigen::Vector3d(1, 2, 10));
  ASSERT_TRUE(pixel);
  EXPECT_NEAR(pixel->x(), 500 * 0.1 + 319.5, 1e-12);
  EXPECT_NEAR(pixel->y(), 400 * 0.2 + 239.5, 1e-12);
  // The principal point's ray is the optical axis.
  const glc::Ray ray = PixelToRay(camera, Eigen::Vector2d(319.5, 239.5));
  EXPECT_LT((ray.direction - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  // Top-left pixel centre is (0,0): its ray passes (-319.5/500, -239.5/400, 1).
  const glc::Ray corner = PixelToRay(camera, Eigen::Vector2d(0, 0));
  const Eigen::Vector3d expected = Eigen::Vector3d(-319.5 / 500, -239.5 / 400, 1).normalized();
  EXPECT_LT((corner.direction - expected).norm(), 1e-15);
}

TEST(Camera, HandWorkedDistortion) {
  // k1 = 0.1 only: x = 0.5, y = 0 -> r2 = 0.25, xd = 0.5 * 1.025.
  Intrinsics in{100, 100, 0, 0, 0, {0.1, 0, 0, 0}};
  const Eigen::Vector2d pixel = NormalizedToPixel(in, Eigen::Vector2d(0.5, 0));
  EXPECT_NEAR(pixel.x(), 100 * 0.5 * 1.025, 1e-12);
  EXPECT_NEAR(pixel.y(), 0, 1e-12);
  // p1 = 0.01 only at (0.5, 0): yd = p1 (r2 + 2 y^2) = 0.0025.
  Intrinsics tangential{100, 100, 0, 0, 0, {0, 0, 0.01, 0}};
  EXPECT_NEAR(NormalizedToPixel(tangential, Eigen::Vector2d(0.5, 0)).y(), 100 * 0.0025, 1e-12);
}

TEST(Camera, MatchesOpenCvProjectPoints) {
  for (const Model& model : Models()) {
    if (model.skew != 0) continue;  // cv::projectPoints has no skew
    SCOPED_TRACE(model.name);
    const Camera camera = MakeCamera(model.distortion);
    std::vector<cv::Point3d> points;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> xy(-0.5, 0.5), z(5, 50);
    std::vector<Eigen::Vector3d> world_points;
    for (int i = 0; i < 50; ++i) {
      const double depth = z(rng);
      const Eigen::Vector3d in_cam(xy(rng) * depth, xy(rng) * depth, depth);
      points.emplace_back(in_cam.x(), in_cam.y(), in_cam.z());
      world_points.push_back(camera.world_from_cam * in_cam);
    }
    std::vector<cv::Point2d> projected;
    cv::Mat distortion(camera.intrinsics.distortion, true);
    if (distortion.empty()) distortion = cv::Mat::zeros(1, 4, CV_64F);
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                      cv::Mat(CameraMatrix(camera.intrinsics)), distortion, projected);
    for (size_t i = 0; i < points.size(); ++i) {
      const auto pixel = ProjectToPixel(camera, world_points[i]);
      ASSERT_TRUE(pixel);
      EXPECT_NEAR(pixel->x(), projected[i].x, 1e-9);
      EXPECT_NEAR(pixel->y(), projected[i].y, 1e-9);
    }
  }
}

TEST(Camera, PixelRayPixelRoundTripEveryModel) {
  for (const Model& model : Models()) {
    SCOPED_TRACE(model.name);
    const Camera camera = MakeCamera(model.distortion, model.skew);
    double worst = 0;
    // A grid from edge to edge, 0.05 px inside the image's outer border.
    constexpr int kSteps = 32;
    for (int i = 0; i <= kSteps; ++i) {
      for (int j = 0; j <= kSteps; ++j) {
        const double u = -0.45 + j * (camera.width - 0.1) / kSteps;
        const double v = -0.45 + i * (camera.height - 0.1) / kSteps;
        const Eigen::Vector2d pixel(u, v);
        const auto ray = TryPixelToRay(camera, pixel);
        ASSERT_TRUE(ray) << "pixel " << u << " " << v;
        EXPECT_NEAR(ray->direction.norm(), 1.0, 1e-14);
        EXPECT_LT((ray->origin - CameraCenter(camera)).norm(), 1e-14);
        const Eigen::Vector3d point = ray->origin + 17.0 * ray->direction;
        const auto back = WorldToPixel(camera, point);
        ASSERT_TRUE(back) << "pixel " << u << " " << v;
        worst = std::max(worst, (*back - pixel).norm());
      }
    }
    EXPECT_LT(worst, kRoundTripPx);
  }
}

TEST(Camera, PointPixelRayRoundTrip) {
  // World point -> pixel -> ray: the ray passes through the point.
  for (const Model& model : Models()) {
    SCOPED_TRACE(model.name);
    const Camera camera = MakeCamera(model.distortion, model.skew);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> xy(-0.5, 0.5), z(1, 100);
    for (int i = 0; i < 200; ++i) {
      const double depth = z(rng);
      const Eigen::Vector3d point =
          camera.world_from_cam * Eigen::Vector3d(xy(rng) * depth, xy(rng) * depth, depth);
      const auto pixel = ProjectToPixel(camera, point);
      ASSERT_TRUE(pixel);
      const glc::Ray ray = PixelToRay(camera, *pixel);
      const Eigen::Vector3d to_point = point - ray.origin;
      const double distance = (to_point - to_point.dot(ray.direction) * ray.direction).norm();
      EXPECT_LT(distance, 1e-9 * depth);
    }
  }
}

TEST(Camera, BehindAndOutside) {
  const Camera camera = MakeCamera({});
  const Eigen::Vector3d ahead = camera.world_from_cam * Eigen::Vector3d(0, 0, 10);
  const Eigen::Vector3d behind = camera.world_from_cam * Eigen::Vector3d(0, 0, -10);
  const Eigen::Vector3d on_plane = camera.world_from_cam * Eigen::Vector3d(1, 0, 0);
  const Eigen::Vector3d aside = camera.world_from_cam * Eigen::Vector3d(10, 0, 1);
  EXPECT_TRUE(WorldToPixel(camera, ahead));
  EXPECT_FALSE(ProjectToPixel(camera, behind));
  EXPECT_FALSE(WorldToPixel(camera, behind));
  EXPECT_FALSE(ProjectToPixel(camera, on_plane));
  EXPECT_TRUE(ProjectToPixel(camera, aside));  // no bounds check
  EXPECT_FALSE(WorldToPixel(camera, aside));
  // Bounds are the pixel edges [-0.5, w - 0.5].
  Camera identity = camera;
  identity.world_from_cam = Eigen::Isometry3d::Identity();
  const auto at_pixel = [&](double u, double v) {
    const auto xy = PixelToNormalized(identity.intrinsics, Eigen::Vector2d(u, v));
    return Eigen::Vector3d(xy->x(), xy->y(), 1.0);
  };
  EXPECT_TRUE(WorldToPixel(identity, at_pixel(-0.49, -0.49)));
  EXPECT_FALSE(WorldToPixel(identity, at_pixel(-0.51, 10)));
  EXPECT_TRUE(WorldToPixel(identity, at_pixel(639.49, 479.49)));
  EXPECT_FALSE(WorldToPixel(identity, at_pixel(639.51, 10)));
}

TEST(Camera, WorldToPixelRejectsFoldedDistortion) {
  // Strong barrel k1 = -0.5: xd = x (1 - 0.5 x^2) peaks at x = 0.816 and comes back
  // to 0 at x = 1.41; a point at x = 1.3 (52 degrees off-axis, outside the lens's
  // field) lands at xd = 0.2 inside the image. It must not be reported there.
  Camera camera;
  camera.width = 640;
  camera.height = 480;
  camera.intrinsics = {300, 300, 319.5, 239.5, 0, {-0.5, 0, 0, 0}};
  const Eigen::Vector3d point(1.3, 0, 1);
  const auto projected = ProjectToPixel(camera, point);
  ASSERT_TRUE(projected);
  EXPECT_GT(projected->x(), -0.5);  // inside the image by the formula...
  EXPECT_LT(projected->x(), 639.5);
  EXPECT_FALSE(WorldToPixel(camera, point));  // ...but not seen
  EXPECT_TRUE(WorldToPixel(camera, Eigen::Vector3d(0.5, 0, 1)));
}

TEST(Camera, UnsupportedDistortionSize) {
  Camera camera = MakeCamera({0.1, 0.2});
  EXPECT_THROW(ProjectToPixel(camera, camera.world_from_cam * Eigen::Vector3d(0, 0, 10)),
               InputError);
}

TEST(Camera, UndistortionMapsMatchOpenCv) {
  for (const Model& model : Models()) {
    if (model.skew != 0) continue;
    SCOPED_TRACE(model.name);
    const Camera camera = MakeCamera(model.distortion);
    const UndistortionMaps maps = ComputeUndistortionMaps(camera);
    EXPECT_TRUE(maps.undistorted.intrinsics.distortion.empty());
    cv::Mat map_x, map_y;
    cv::Mat distortion(camera.intrinsics.distortion, true);
    const cv::Mat k(CameraMatrix(camera.intrinsics));
    cv::initUndistortRectifyMap(k, distortion, cv::Mat(), k, cv::Size(camera.width, camera.height),
                                CV_32FC1, map_x, map_y);
    double worst = 0;
    for (int v = 0; v < camera.height; ++v) {
      for (int u = 0; u < camera.width; ++u) {
        worst =
            std::max<double>(worst, std::abs(maps.map_x.at<float>(v, u) - map_x.at<float>(v, u)));
        worst =
            std::max<double>(worst, std::abs(maps.map_y.at<float>(v, u) - map_y.at<float>(v, u)));
      }
    }
    // Both are float maps of the same formula: a few float ulps at |x| ~ 1000.
    EXPECT_LT(worst, 1e-3);
  }
}

TEST(Camera, UndistortionMapsAreConsistentWithTheModel) {
  // With skew (which OpenCV's map ignores): map(u,v) is where the undistorted
  // pixel's ray lands in the distorted camera.
  const Camera camera = MakeCamera(Models()[5].distortion, Models()[5].skew);
  const UndistortionMaps maps = ComputeUndistortionMaps(camera);
  for (int v = 0; v < camera.height; v += 37) {
    for (int u = 0; u < camera.width; u += 41) {
      const glc::Ray ray = PixelToRay(maps.undistorted, Eigen::Vector2d(u, v));
      const auto pixel = ProjectToPixel(camera, ray.origin + ray.direction);
      ASSERT_TRUE(pixel);
      EXPECT_NEAR(maps.map_x.at<float>(v, u), pixel->x(), 1e-3);
      EXPECT_NEAR(maps.map_y.at<float>(v, u), pixel->y(), 1e-3);
    }
  }
}

TEST(Camera, LookAtAxes) {
  const Eigen::Isometry3d pose =
      LookAt(Eigen::Vector3d(10, 0, 0), Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d::UnitZ());
  // Looking along -x with z up: right is +y, image down is -z.
  EXPECT_LT((pose.linear().col(0) - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  EXPECT_LT((pose.linear().col(1) + Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_NEAR(pose.linear().determinant(), 1.0, 1e-15);
  EXPECT_THROW(LookAt(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ()),
               InputError);
  EXPECT_NEAR(FocalFromHorizontalFov(640, M_PI / 2), 320.0, 1e-12);
}

}  // namespace
}  // namespace rayspace::calib

#include "calib/path.h"

#include <cmath>

#include <gtest/gtest.h>

#include "base/error.h"

namespace rayspace::calib {
namespace {

// Poses are built from closed forms, so they are exact to rounding of metre-scale
// numbers: 1e-12 m / 1e-12 rad.
constexpr double kExact = 1e-12;

void ExpectRotation(const Camera& camera) {
  const Eigen::Matrix3d r = camera.world_from_cam.linear();
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), kExact);
  EXPECT_NEAR(r.determinant(), 1.0, kExact);
}

TEST(FlightPath, LineNadirDefaults) {
  FlightPathOptions options;  // (-100,0) -> (100,0) at 80 m, 60 frames, nadir
  const auto cameras = GenerateFlightPath(options);
  ASSERT_EQ(cameras.size(), 60u);
  for (size_t i = 0; i < cameras.size(); ++i) {
    const Eigen::Vector3d c = CameraCenter(cameras[i]);
    EXPECT_NEAR(c.x(), -100 + 200.0 * i / 59, kExact * 100);
    EXPECT_NEAR(c.y(), 0, kExact);
    EXPECT_NEAR(c.z(), 80, kExact);
    EXPECT_LT((OpticalAxis(cameras[i]) + Eigen::Vector3d::UnitZ()).norm(), kExact);
    // Image up (-y) points along the direction of travel (+x); right is -y world.
    EXPECT_LT((-cameras[i].world_from_cam.linear().col(1) - Eigen::Vector3d::UnitX()).norm(),
              kExact);
    EXPECT_LT((cameras[i].world_from_cam.linear().col(0) + Eigen::Vector3d::UnitY()).norm(),
              kExact);
    ExpectRotation(cameras[i]);
  }
  // 60 degree horizontal field of view over 640 px.
  EXPECT_NEAR(cameras[0].intrinsics.fx, 320 / std::tan(M_PI / 6), 1e-9);
  EXPECT_DOUBLE_EQ(cameras[0].intrinsics.cx, 319.5);
  EXPECT_DOUBLE_EQ(cameras[0].intrinsics.cy, 239.5);
  // The scene origin below the middle of the flight projects to the image centre row.
  const auto pixel = WorldToPixel(cameras[0], Eigen::Vector3d(-100, 0, 0));
  ASSERT_TRUE(pixel);
  EXPECT_NEAR(pixel->x(), 319.5, 1e-9);
  EXPECT_NEAR(pixel->y(), 239.5, 1e-9);
}

TEST(FlightPath, ObliqueAndHeadingOffset) {
  FlightPathOptions options;
  options.from = {0, 0};
  options.to = {0, 50};  // heading +y
  options.pitch_deg = 30;
  options.heading_offset_deg = -90;  // look to the right of the track
  options.frame_count = 3;
  const auto cameras = GenerateFlightPath(options);
  // Heading +y turned by -90 degrees (clockwise from above) is +x.
  const Eigen::Vector3d expected(std::cos(M_PI / 6), 0, -std::sin(M_PI / 6));
  for (const Camera& camera : cameras) {
    EXPECT_LT((OpticalAxis(camera) - expected).norm(), kExact);
    ExpectRotation(camera);
    // Horizon stays level: camera x is horizontal.
    EXPECT_NEAR(camera.world_from_cam.linear().col(0).z(), 0, kExact);
    // Image down has a negative z component (looks down-ish).
    EXPECT_LT(camera.world_from_cam.linear().col(1).z(), 0);
  }
  EXPECT_NEAR(CameraCenter(cameras[1]).y(), 25, kExact);
}

TEST(FlightPath, LineByHeadingAndLength) {
  FlightPathOptions options;
  options.from = {10, 20};
  options.line_length = 50;
  options.line_heading_deg = 90;  // +y
  options.frame_count = 6;
  const auto cameras = GenerateFlightPath(options);
  ASSERT_EQ(cameras.size(), 6u);
  EXPECT_EQ(CameraCenter(cameras.back()), Eigen::Vector3d(10, 70, 80));  // exact at 90 degrees
  // Nadir, image up along +y.
  EXPECT_LT((-cameras[0].world_from_cam.linear().col(1) - Eigen::Vector3d::UnitY()).norm(), kExact);
  options.line_heading_deg = 30;
  const Eigen::Vector3d end = CameraCenter(GenerateFlightPath(options).back());
  EXPECT_NEAR(end.x(), 10 + 50 * std::cos(M_PI / 6), 1e-12);
  EXPECT_NEAR(end.y(), 20 + 50 * std::sin(M_PI / 6), 1e-12);
  options.line_length = -1;
  EXPECT_THROW(GenerateFlightPath(options), InputError);
}

TEST(FlightPath, Spacing) {
  FlightPathOptions options;
  options.frame_count = 0;
  options.spacing = 30;  // length 200 -> 0, 30, ..., 180
  const auto cameras = GenerateFlightPath(options);
  ASSERT_EQ(cameras.size(), 7u);
  EXPECT_NEAR(CameraCenter(cameras[6]).x(), 80, kExact * 100);
  options.spacing = 50;  // exactly divides: includes the end
  EXPECT_EQ(GenerateFlightPath(options).size(), 5u);
}

TEST(FlightPath, ArcCentresOnCircleAndTangentHeading) {
  FlightPathOptions options;
  options.shape = FlightShape::kArc;
  options.arc_center = {5, -3};
  options.arc_radius = 70;
  options.arc_start_deg = 0;
  options.arc_end_deg = 180;
  options.frame_count = 13;
  options.pitch_deg = 0;  // horizontal: optical axis = tangent
  const auto cameras = GenerateFlightPath(options);
  ASSERT_EQ(cameras.size(), 13u);
  for (size_t i = 0; i < cameras.size(); ++i) {
    const Eigen::Vector3d c = CameraCenter(cameras[i]);
    EXPECT_NEAR((c.head<2>() - Eigen::Vector2d(5, -3)).norm(), 70, kExact * 100);
    EXPECT_NEAR(c.z(), 80, kExact);
    const double angle = M_PI * i / 12;
    EXPECT_NEAR(c.x(), 5 + 70 * std::cos(angle), 1e-10);
    const Eigen::Vector3d tangent(-std::sin(angle), std::cos(angle), 0);
    EXPECT_LT((OpticalAxis(cameras[i]) - tangent).norm(), kExact);
  }
  // Clockwise when end < start.
  options.arc_end_deg = -90;
  const auto clockwise = GenerateFlightPath(options);
  EXPECT_LT(CameraCenter(clockwise[1]).y(), -3);
}

TEST(FlightPath, WaypointCurvePassesThroughWaypoints) {
  FlightPathOptions options;
  options.shape = FlightShape::kWaypoints;
  options.waypoints = {{-100, -80, 70}, {-20, 40, 90}, {60, -10, 80}, {100, 90, 75}};
  options.frame_count = 400;
  const auto cameras = GenerateFlightPath(options);
  ASSERT_EQ(cameras.size(), 400u);
  // Ends exact.
  EXPECT_LT((CameraCenter(cameras.front()) - options.waypoints.front()).norm(), 1e-9);
  EXPECT_LT((CameraCenter(cameras.back()) - options.waypoints.back()).norm(), 1e-9);
  // The curve passes through every waypoint: dense curve points come within
  // half a sample step of each.
  const double length = FlightPathLength(options);
  EXPECT_GT(length, 0);
  const int samples = 20000;
  std::vector<double> s;
  for (int k = 0; k <= samples; ++k) s.push_back(length * k / samples);
  const auto dense = FlightPathPoints(options, s);
  for (const Eigen::Vector3d& waypoint : options.waypoints) {
    double nearest = 1e300;
    for (const Eigen::Vector3d& p : dense) nearest = std::min(nearest, (p - waypoint).norm());
    EXPECT_LT(nearest, 0.5 * length / samples * 1.01);
  }
  // Frames are equally spaced along the curve: the arc length between
  // neighbours, measured by summing 50 short chords of the curve, is length/(n-1)
  // to 1e-5 (chord sums of 1.8 cm steps miss ~1e-7 relative at curvature < 0.1/m).
  const double step = length / (cameras.size() - 1);
  for (size_t i = 1; i < cameras.size(); i += 37) {
    double arc = 0;
    Eigen::Vector3d previous = CameraCenter(cameras[i - 1]);
    std::vector<double> sub;
    for (int k = 1; k <= 50; ++k) sub.push_back(step * (i - 1) + step * k / 50.0);
    for (const Eigen::Vector3d& next : FlightPathPoints(options, sub)) {
      arc += (next - previous).norm();
      previous = next;
    }
    EXPECT_NEAR(arc, step, 1e-5 * step);
    EXPECT_LT((previous - CameraCenter(cameras[i])).norm(), 1e-9);
  }
  for (size_t i = 0; i < cameras.size(); ++i) {
    ExpectRotation(cameras[i]);
    // Nadir: optical axis straight down; image up along the horizontal tangent
    // (central difference over +-1 mm: angle error ~1e-6 rad at curvature 0.1/m).
    EXPECT_LT((OpticalAxis(cameras[i]) + Eigen::Vector3d::UnitZ()).norm(), kExact);
    const double si = step * i;
    const auto ends =
        FlightPathPoints(options, {std::max(si - 1e-3, 0.0), std::min(si + 1e-3, length)});
    Eigen::Vector3d tangent = ends[1] - ends[0];
    tangent.z() = 0;
    const Eigen::Vector3d up_in_image = -cameras[i].world_from_cam.linear().col(1);
    EXPECT_GT(up_in_image.dot(tangent.normalized()), 1 - 1e-9);
  }
}

TEST(FlightPath, BadOptions) {
  FlightPathOptions options;
  options.to = options.from;
  EXPECT_THROW(GenerateFlightPath(options), InputError);
  options = {};
  options.frame_count = 0;
  options.spacing = 0;
  EXPECT_THROW(GenerateFlightPath(options), InputError);
  options = {};
  options.pitch_deg = 100;
  EXPECT_THROW(GenerateFlightPath(options), InputError);
  options = {};
  options.image.horizontal_fov_deg = 180;
  EXPECT_THROW(GenerateFlightPath(options), InputError);
  options = {};
  options.shape = FlightShape::kWaypoints;
  options.waypoints = {{0, 0, 80}};
  EXPECT_THROW(GenerateFlightPath(options), InputError);
  options.waypoints = {{0, 0, 80}, {0, 0, 80}};
  EXPECT_THROW(GenerateFlightPath(options), InputError);
  options.waypoints = {{0, 0, 80}, {0, 0, 100}};  // vertical: no heading
  EXPECT_THROW(GenerateFlightPath(options), InputError);
  options = {};
  options.shape = FlightShape::kArc;
  options.arc_radius = -1;
  EXPECT_THROW(GenerateFlightPath(options), InputError);
}

TEST(Turntable, OpticalAxesThroughCentre) {
  TurntableOptions options;
  options.center = {1, 2, 0.5};
  options.radius = 4;
  options.elevation_deg = 30;
  options.frame_count = 24;
  const auto cameras = GenerateTurntable(options);
  ASSERT_EQ(cameras.size(), 24u);
  for (size_t i = 0; i < cameras.size(); ++i) {
    const Camera& camera = cameras[i];
    ExpectRotation(camera);
    const Eigen::Vector3d c = CameraCenter(camera);
    EXPECT_NEAR((c - options.center).norm(), 4, kExact);
    EXPECT_NEAR(c.z() - 0.5, 4 * std::sin(M_PI / 6), kExact);
    // The optical axis passes through the centre: it projects to the principal point.
    const auto pixel = WorldToPixel(camera, options.center);
    ASSERT_TRUE(pixel);
    EXPECT_NEAR(pixel->x(), camera.intrinsics.cx, 1e-9);
    EXPECT_NEAR(pixel->y(), camera.intrinsics.cy, 1e-9);
    // Image up is towards +axis, horizon level.
    EXPECT_LT(camera.world_from_cam.linear().col(1).z(), 0);
    EXPECT_NEAR(camera.world_from_cam.linear().col(0).z(), 0, kExact);
    // Full turn: 15 degree steps, counter-clockwise about +z from +x.
    const double angle = 2 * M_PI * i / 24;
    EXPECT_NEAR(c.x() - 1, 4 * std::cos(M_PI / 6) * std::cos(angle), kExact);
    EXPECT_NEAR(c.y() - 2, 4 * std::cos(M_PI / 6) * std::sin(angle), kExact);
  }
}

TEST(Turntable, PartialRangeIncludesEndsAndTiltedAxis) {
  TurntableOptions options;
  options.axis = Eigen::Vector3d(0, 1, 1);  // tilted
  options.start_deg = -45;
  options.end_deg = 45;
  options.frame_count = 7;
  options.elevation_deg = -10;
  const auto cameras = GenerateTurntable(options);
  ASSERT_EQ(cameras.size(), 7u);
  const Eigen::Vector3d axis = options.axis.normalized();
  std::vector<Eigen::Vector3d> radial;
  for (const Camera& camera : cameras) {
    const auto pixel = WorldToPixel(camera, options.center);
    ASSERT_TRUE(pixel);
    EXPECT_NEAR(pixel->x(), camera.intrinsics.cx, 1e-9);
    const Eigen::Vector3d c = CameraCenter(camera);
    EXPECT_NEAR(c.dot(axis), 5 * std::sin(-10 * M_PI / 180), kExact);
    radial.push_back((c - c.dot(axis) * axis).normalized());
  }
  // First to last spans 90 degrees about the axis.
  EXPECT_NEAR(std::acos(radial.front().dot(radial.back())), M_PI / 2, 1e-12);
  EXPECT_NEAR(radial.front().cross(radial.back()).dot(axis), 1.0, 1e-12);  // right-handed
}

TEST(Turntable, BadOptions) {
  TurntableOptions options;
  options.elevation_deg = 90;
  EXPECT_THROW(GenerateTurntable(options), InputError);
  options = {};
  options.radius = 0;
  EXPECT_THROW(GenerateTurntable(options), InputError);
  options = {};
  options.axis = Eigen::Vector3d::Zero();
  EXPECT_THROW(GenerateTurntable(options), InputError);
  options = {};
  options.frame_count = 0;
  EXPECT_THROW(GenerateTurntable(options), InputError);
}

}  // namespace
}  // namespace rayspace::calib

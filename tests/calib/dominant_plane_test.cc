// The scene's dominant plane from a sequence (calib/dominant_plane.h) for any
// world orientation: from depth maps (RANSAC + least squares), from the cameras
// of a flight (z-up, y-up, tilted), for a turntable (the views look along it).
#include "calib/dominant_plane.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "base/error.h"
#include "calib/path.h"
#include "io/image_io.h"
#include "tests/pinhole_camera.h"

namespace rayspace::calib {
namespace {

namespace fs = std::filesystem;

Camera Looking(const Eigen::Vector3d& center, const Eigen::Vector3d& axis,
               const Eigen::Vector3d& up) {
  return test_support::PinholeCamera(80, 60, 70, LookAt(center, axis, up));
}

Sequence Flight(const Eigen::Vector3d& up, const Eigen::Vector3d& along, double height) {
  Sequence sequence;
  sequence.kind = SequenceKind::kFlightPath;
  for (int i = 0; i < 5; ++i) {
    View view;
    view.id = std::to_string(i);
    // Nadir, with the image's "up" along the flight (LookAt needs an up not parallel to the axis).
    view.camera = Looking(height * up + (i - 2) * 4.0 * along, -up, along);
    sequence.views.push_back(view);
  }
  return sequence;
}

TEST(DominantPlane, FlightFromCamerasInAnyOrientation) {
  for (const Eigen::Vector3d& up :
       {Eigen::Vector3d::UnitZ().eval(), Eigen::Vector3d::UnitY().eval(),
        Eigen::Vector3d(0.3, -0.5, 0.8).normalized().eval()}) {
    const Eigen::Vector3d along = up.unitOrthogonal();
    const PlaneEstimate estimate = EstimateDominantPlane(Flight(up, along, 40));
    EXPECT_EQ(estimate.source, "cameras");
    EXPECT_NEAR(estimate.plane.normal.dot(up), 1.0, 1e-12) << up.transpose();
    EXPECT_NEAR(glc::SignedDistance(estimate.plane, Eigen::Vector3d::Zero()), 0.0, 1e-9);
    EXPECT_TRUE(ViewsLookingAlong(Flight(up, along, 40), estimate.plane).empty());
  }
}

TEST(DominantPlane, CamerasAboveNothingGetAGuessedDistance) {
  // The world origin is at the first camera (as in a COLMAP model): the plane
  // cannot pass through it; it is put where consecutive views overlap by 2/3.
  Sequence sequence = Flight(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), 0);
  const PlaneEstimate estimate = EstimateDominantPlane(sequence);
  EXPECT_NEAR(estimate.plane.normal.z(), 1.0, 1e-12);
  // 3 * baseline 4 * fx 70 / width 80 = 10.5 below the cameras.
  EXPECT_NEAR(SignedDistance(estimate.plane, CameraCenter(sequence.views[0].camera)), 10.5, 1e-9);
  EXPECT_NE(estimate.note.find("guessed"), std::string::npos);
}

TEST(DominantPlane, FittedToSparsePointsWithoutDepthMaps) {
  // The flight above nothing (as in a COLMAP model) and the model's points: most
  // on a tilted ground 30 m below the cameras, some on a box, some stray.
  Sequence sequence = Flight(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), 0);
  const glc::Plane ground{Eigen::Vector3d(0, 0, -30), Eigen::Vector3d(0.1, -0.05, 1).normalized()};
  Eigen::Vector3d e1, e2;
  glc::PlaneBasis(ground.normal, &e1, &e2);
  for (int i = 0; i < 300; ++i) {
    const double a = std::fmod(i * 7.31, 40) - 20, b = std::fmod(i * 3.77, 30) - 15;
    Eigen::Vector3d p = ground.point + a * e1 + b * e2;
    if (i % 5 == 0) p += 4 * ground.normal;                       // the box
    if (i % 17 == 0) p += (i % 2 ? -9.0 : 13.0) * ground.normal;  // stray
    sequence.sparse_points.push_back(p);
  }
  const PlaneEstimate estimate = EstimateDominantPlane(sequence);
  EXPECT_EQ(estimate.source, "sparse_points");
  EXPECT_NEAR(estimate.plane.normal.dot(ground.normal), 1.0, 1e-9);
  EXPECT_NEAR(glc::SignedDistance(estimate.plane, ground.point), 0.0, 1e-6);
  EXPECT_NE(estimate.note.find("300 sparse points"), std::string::npos) << estimate.note;
  // Cameras only: the points are not used.
  EXPECT_EQ(EstimateDominantPlane(sequence, false).source, "cameras");
  // Too few points on any one plane: the cameras again.
  sequence.sparse_points.resize(2);
  EXPECT_EQ(EstimateDominantPlane(sequence).source, "cameras");
}

TEST(DominantPlane, TurntableViewsLookAlongIt) {
  Sequence sequence;
  sequence.kind = SequenceKind::kTurntable;
  for (int i = 0; i < 12; ++i) {
    const double a = 2 * 3.14159265358979 * i / 12;
    View view;
    view.id = std::to_string(i);
    const Eigen::Vector3d center(5 * std::cos(a), 1, 5 * std::sin(a));  // y-up orbit at y = 1
    view.camera = Looking(center, Eigen::Vector3d(0, 1, 0) - center, Eigen::Vector3d::UnitY());
    sequence.views.push_back(view);
  }
  const PlaneEstimate estimate = EstimateDominantPlane(sequence);
  EXPECT_EQ(estimate.source, "turntable");
  EXPECT_NEAR(std::abs(estimate.plane.normal.y()), 1.0, 1e-9);
  EXPECT_NEAR(estimate.plane.point.y(), 1.0, 1e-9);
  EXPECT_EQ(ViewsLookingAlong(sequence, estimate.plane).size(), 12u);
  EXPECT_NE(LookingAlongWarning(sequence, estimate.plane, "the plane").find("12 of 12 views"),
            std::string::npos);
}

// A flight over a tilted ground (normal n through q) whose depth maps are
// written to `dir`; with `box`, a box top 6 m above the ground covers part of
// the views (pixels x < 20, y < 30).
Sequence TiltedGroundFlight(const fs::path& dir, const Eigen::Vector3d& n, const Eigen::Vector3d& q,
                            bool box) {
  fs::create_directories(dir);
  Sequence sequence = Flight(n, n.unitOrthogonal(), 40);
  for (View& view : sequence.views) {
    view.camera.world_from_cam.translation() += q;
    cv::Mat depth(view.camera.height, view.camera.width, CV_32FC1);
    const Eigen::Vector3d axis = OpticalAxis(view.camera);
    for (int y = 0; y < depth.rows; ++y) {
      for (int x = 0; x < depth.cols; ++x) {
        const glc::Ray ray = PixelToRay(view.camera, Eigen::Vector2d(x, y));
        const bool on_box = box && x < 20 && y < 30;
        const glc::Plane surface{q + (on_box ? 6.0 : 0.0) * n, n};
        const double t = glc::PlaneRayParameter(surface, ray.origin, ray.direction);
        depth.at<float>(y, x) = static_cast<float>(t * ray.direction.dot(axis));
      }
    }
    view.depth = dir / (view.id + ".exr");
    io::WriteImage(*view.depth, depth, io::PixelType::kFloat);
  }
  return sequence;
}

TEST(DominantPlane, FittedToDepthMapsOfATiltedGroundWithABox) {
  const fs::path dir =
      fs::temp_directory_path() / ("rayspace_dominant_plane_test_" + std::to_string(::getpid()));
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.1, 1).normalized();
  const Eigen::Vector3d q(1, 2, -3);
  const Sequence sequence = TiltedGroundFlight(dir / "box", n, q, true);
  const PlaneEstimate estimate = EstimateDominantPlane(sequence);
  EXPECT_EQ(estimate.source, "depth_maps");
  EXPECT_NEAR(estimate.plane.normal.dot(n), 1.0, 1e-6);
  EXPECT_NEAR(SignedDistance(estimate.plane, q), 0.0, 1e-3);
  EXPECT_GT(estimate.inlier_fraction, 0.7);
  // The box (6 m over a 40 m median depth) is what keeps the scene from being flat.
  const std::optional<double> with_box = PlaneFlatness(sequence, estimate.plane);
  ASSERT_TRUE(with_box.has_value());
  EXPECT_NEAR(*with_box, 6.0 / 40, 0.03);

  const Sequence flat = TiltedGroundFlight(dir / "flat", n, q, false);
  const std::optional<double> ground = PlaneFlatness(flat, EstimateDominantPlane(flat).plane);
  ASSERT_TRUE(ground.has_value());
  EXPECT_LT(*ground, 1e-5);
  // Measured against another plane (1 m higher), the same ground is not flat on it.
  EXPECT_NEAR(*PlaneFlatness(flat, {q + n, n}), 1.0 / 40, 0.005);
  // Without depth maps there is nothing to measure.
  EXPECT_FALSE(PlaneFlatness(Flight(n, n.unitOrthogonal(), 40), {q, n}).has_value());
  fs::remove_all(dir);
}

TEST(DominantPlane, NoViewsIsAnError) {
  EXPECT_THROW(EstimateDominantPlane(Sequence{}), InputError);
}

}  // namespace
}  // namespace rayspace::calib

#include "calib/reprojection_error.h"

#include <random>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "tests/calib/test_util.h"

namespace rayspace::calib {
namespace {

std::array<double, 6> CamFromWorldBlock(const Camera& camera) {
  const Eigen::Isometry3d cam_from_world = camera.world_from_cam.inverse();
  const Eigen::Matrix3d r = cam_from_world.linear();
  std::array<double, 6> block;
  // ceres wants a column-major 3x3.
  ceres::RotationMatrixToAngleAxis(ceres::ColumnMajorAdapter3x3(r.data()), block.data());
  for (int i = 0; i < 3; ++i) block[3 + i] = cam_from_world.translation()[i];
  return block;
}

Camera TestCamera() {
  Camera camera;
  camera.width = 640;
  camera.height = 480;
  camera.intrinsics = {530, 525, 322, 241, 1.5, {0.4, -0.1, 0.001, 0.002, 0.01, 0.7, -0.05, 0.02}};
  std::mt19937 rng(17);
  camera.world_from_cam.linear() = testing::RandomRotation(rng);
  camera.world_from_cam.translation() = Eigen::Vector3d(2, -1, 3);
  return camera;
}

TEST(ReprojectionError, SameModelAsProjectToPixel) {
  const Camera camera = TestCamera();
  const auto pose = CamFromWorldBlock(camera);
  const Intrinsics& in = camera.intrinsics;
  const double intrinsics[5] = {in.fx, in.fy, in.cx, in.cy, in.skew};
  const auto k = PaddedDistortion(in.distortion);
  const Eigen::Vector3d point = camera.world_from_cam * Eigen::Vector3d(0.3, -0.2, 4);
  const auto pixel = ProjectToPixel(camera, point);
  ASSERT_TRUE(pixel);
  const ReprojectionError error(*pixel + Eigen::Vector2d(0.25, -0.5), point);
  double residual[2];
  ASSERT_TRUE(error(pose.data(), intrinsics, k.data(), residual));
  EXPECT_NEAR(residual[0], -0.25, 1e-9);
  EXPECT_NEAR(residual[1], 0.5, 1e-9);
  // Behind the camera: the functor refuses instead of returning a NaN.
  const ReprojectionError behind(*pixel, camera.world_from_cam * Eigen::Vector3d(0, 0, -4));
  EXPECT_FALSE(behind(pose.data(), intrinsics, k.data(), residual));
}

TEST(ReprojectionError, CeresRecoversAPerturbedPose) {
  const Camera camera = TestCamera();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> xy(-0.4, 0.4), z(3, 8);
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector3d>> observations;
  for (int i = 0; i < 40; ++i) {
    const double depth = z(rng);
    const Eigen::Vector3d point =
        camera.world_from_cam * Eigen::Vector3d(xy(rng) * depth, xy(rng) * depth, depth);
    observations.emplace_back(*ProjectToPixel(camera, point), point);
  }
  const auto truth = CamFromWorldBlock(camera);
  auto pose = truth;
  pose[0] += 0.05;
  pose[1] -= 0.03;
  pose[2] += 0.02;
  pose[3] += 0.2;
  pose[5] -= 0.3;
  const Intrinsics& in = camera.intrinsics;
  double intrinsics[5] = {in.fx, in.fy, in.cx, in.cy, in.skew};
  auto k = PaddedDistortion(in.distortion);
  ceres::Problem problem;
  for (const auto& [pixel, point] : observations) {
    problem.AddResidualBlock(ReprojectionError::Create(pixel, point), nullptr, pose.data(),
                             intrinsics, k.data());
  }
  problem.SetParameterBlockConstant(intrinsics);
  problem.SetParameterBlockConstant(k.data());
  ceres::Solver::Options options;
  options.max_num_iterations = 50;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  // Exact observations: the pose comes back to rounding (1e-9 rad / m).
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(pose[i], truth[i], 1e-9) << i;
  EXPECT_LT(summary.final_cost, 1e-16);
}

}  // namespace
}  // namespace rayspace::calib

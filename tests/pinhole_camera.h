// The test cameras of every folder: an undistorted pinhole of width x height
// pixels, square pixels of focal length focal_px, the principal point at the
// image centre ((width - 1) / 2, (height - 1) / 2), posed by world_from_cam.
#pragma once

#include <Eigen/Geometry>

#include "calib/camera.h"

namespace rayspace::test_support {

inline calib::Camera PinholeCamera(
    int width, int height, double focal_px,
    const Eigen::Isometry3d& world_from_cam = Eigen::Isometry3d::Identity()) {
  calib::Camera camera;
  camera.width = width;
  camera.height = height;
  camera.intrinsics.fx = camera.intrinsics.fy = focal_px;
  camera.intrinsics.cx = (width - 1) / 2.0;
  camera.intrinsics.cy = (height - 1) / 2.0;
  camera.world_from_cam = world_from_cam;
  return camera;
}

// The pose whose camera axes x, y, z are the columns of `axes` (in the world),
// with the camera centre at `center`.
inline Eigen::Isometry3d CameraPose(const Eigen::Matrix3d& axes, const Eigen::Vector3d& center) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = axes;
  pose.translation() = center;
  return pose;
}

}  // namespace rayspace::test_support

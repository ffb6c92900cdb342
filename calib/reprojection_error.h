// Ceres cost functor for the camera model of calib/camera.h: the reprojection
// error of a world point observed at a pixel. It calls the same templates the
// double-precision API uses (CameraPointToPixel), so a bundle adjustment or pose
// refinement sees exactly the model that rendering and import use.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

#include "calib/camera.h"

namespace rayspace::calib {

// Residual (2, pixels): projected - observed.
// Parameter blocks:
//   cam_from_world[6]: angle-axis rotation (3, radians) then translation (3, world
//                      units): X_cam = R X_world + t (OpenCV's rvec/tvec);
//   intrinsics[5]:     fx fy cx cy skew (pixels);
//   distortion[8]:     k1 k2 p1 p2 k3 k4 k5 k6 (hold constant what the model lacks).
// A point behind the camera makes the functor return false: Ceres rejects that
// step instead of seeing a NaN.
struct ReprojectionError {
  ReprojectionError(const Eigen::Vector2d& observed_px, const Eigen::Vector3d& point_in_world)
      : observed_px(observed_px), point_in_world(point_in_world) {}

  template <typename T>
  bool operator()(const T* cam_from_world, const T* intrinsics, const T* distortion,
                  T* residual) const {
    const T point[3] = {T(point_in_world.x()), T(point_in_world.y()), T(point_in_world.z())};
    T point_in_cam[3];
    ceres::AngleAxisRotatePoint(cam_from_world, point, point_in_cam);
    for (int i = 0; i < 3; ++i) point_in_cam[i] += cam_from_world[3 + i];
    if (!(point_in_cam[2] > T(0))) return false;  // behind: Ceres rejects the step
    T pixel[2];
    CameraPointToPixel(intrinsics, distortion, point_in_cam, pixel);
    residual[0] = pixel[0] - T(observed_px.x());
    residual[1] = pixel[1] - T(observed_px.y());
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed_px,
                                     const Eigen::Vector3d& point_in_world) {
    return new ceres::AutoDiffCostFunction<ReprojectionError, 2, 6, 5, kMaxDistortion>(
        new ReprojectionError(observed_px, point_in_world));
  }

  Eigen::Vector2d observed_px;
  Eigen::Vector3d point_in_world;
};

}  // namespace rayspace::calib

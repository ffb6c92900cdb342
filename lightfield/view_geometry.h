// Internal to lightfield/ (not installed, not for other modules): a source view's
// camera flattened for the light field's inner loops, and the projections they use.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Core>

#include "calib/camera.h"

namespace rayspace::lightfield {

// A view's geometry, flattened for the inner loops.
struct ViewGeometry {
  Eigen::Matrix3d cam_from_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double fx = 1, fy = 1, cx = 0, cy = 0, skew = 0;
  std::array<double, calib::kMaxDistortion> k{};
  bool distorted = false;
  int width = 0, height = 0;
};

// The flattened geometry of a (validated) camera.
inline ViewGeometry FlattenCamera(const calib::Camera& camera) {
  ViewGeometry g;
  g.cam_from_world = camera.world_from_cam.rotation().transpose();
  g.center = calib::CameraCenter(camera);
  const calib::Intrinsics& in = camera.intrinsics;
  g.fx = in.fx;
  g.fy = in.fy;
  g.cx = in.cx;
  g.cy = in.cy;
  g.skew = in.skew;
  g.k = calib::PaddedDistortion(in.distortion);
  g.distorted = std::any_of(g.k.begin(), g.k.end(), [](double c) { return c != 0; });
  g.width = camera.width;
  g.height = camera.height;
  return g;
}

// Camera-frame point -> pixel (the calib model, inlined for speed). z > 0.
inline Eigen::Vector2d CamToPixel(const ViewGeometry& g, const Eigen::Vector3d& p) {
  double x = p.x() / p.z(), y = p.y() / p.z();
  if (g.distorted) {
    double xd, yd;
    calib::DistortNormalized(g.k.data(), x, y, &xd, &yd);
    x = xd;
    y = yd;
  }
  return {g.fx * x + g.skew * y + g.cx, g.fy * y + g.cy};
}

inline bool InsideImage(const ViewGeometry& g, const Eigen::Vector2d& px) {
  return px.x() >= -0.5 && px.y() >= -0.5 && px.x() <= g.width - 0.5 && px.y() <= g.height - 0.5;
}

// Angle between two vectors, accurate for small angles.
inline double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace rayspace::lightfield

#include "calib/camera.h"

#include <sstream>

#include <ceres/jet.h>

#include "base/error.h"

namespace rayspace::calib {
namespace {

// Newton's iteration for the inverse distortion stops when the distorted point
// matches to this (normalised units; 1e-12 is ~1e-9 px at f = 1000 px, far below
// any calibration's accuracy, and well above double rounding of |x| <~ 10).
constexpr double kUndistortTolerance = 1e-12;
constexpr int kUndistortMaxIterations = 50;
// WorldToPixel's fold check: the inverse of the projected pixel must give back the
// point's normalised coordinates to this (relative to 1 + |xy|).
constexpr double kFoldTolerance = 1e-6;

bool HasDistortion(const std::array<double, kMaxDistortion>& k) {
  for (double c : k) {
    if (c != 0) return true;
  }
  return false;
}

std::array<double, 5> IntrinsicsArray(const Intrinsics& in) {
  return {in.fx, in.fy, in.cx, in.cy, in.skew};
}

}  // namespace

std::array<double, kMaxDistortion> PaddedDistortion(const std::vector<double>& distortion) {
  const size_t n = distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8) {
    throw InputError(
        "distortion: expected 0, 4, 5 or 8 coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6]]), got " +
        std::to_string(n));
  }
  std::array<double, kMaxDistortion> k{};
  for (size_t i = 0; i < n; ++i) k[i] = distortion[i];
  return k;
}

Eigen::Vector3d CameraCenter(const Camera& camera) { return camera.world_from_cam.translation(); }

Eigen::Vector3d OpticalAxis(const Camera& camera) {
  return camera.world_from_cam.linear().col(2).normalized();
}

Eigen::Vector2d NormalizedToPixel(const Intrinsics& intrinsics, const Eigen::Vector2d& xy) {
  const auto k = PaddedDistortion(intrinsics.distortion);
  const auto in = IntrinsicsArray(intrinsics);
  const double point[3] = {xy.x(), xy.y(), 1.0};
  Eigen::Vector2d pixel;
  CameraPointToPixel(in.data(), k.data(), point, pixel.data());
  return pixel;
}

std::optional<Eigen::Vector2d> PixelToNormalized(const Intrinsics& intrinsics,
                                                 const Eigen::Vector2d& pixel) {
  RAYSPACE_CHECK(intrinsics.fx != 0 && intrinsics.fy != 0, "zero focal length");
  // Undo the camera matrix: distorted normalised coordinates.
  const double yd = (pixel.y() - intrinsics.cy) / intrinsics.fy;
  const double xd = (pixel.x() - intrinsics.cx - intrinsics.skew * yd) / intrinsics.fx;
  const auto k = PaddedDistortion(intrinsics.distortion);
  if (!HasDistortion(k)) return Eigen::Vector2d(xd, yd);

  // Newton on f(x, y) = distort(x, y) - (xd, yd), Jacobian by dual numbers from
  // the same template the projection uses. Start at the distorted point: real
  // lenses distort little, so the root of the unfolded branch is close.
  using Jet = ceres::Jet<double, 2>;
  std::array<Jet, kMaxDistortion> kj;
  for (int i = 0; i < kMaxDistortion; ++i) kj[i] = Jet(k[i]);
  Eigen::Vector2d xy(xd, yd);
  for (int iteration = 0; iteration < kUndistortMaxIterations; ++iteration) {
    Jet fx, fy;
    DistortNormalized(kj.data(), Jet(xy.x(), 0), Jet(xy.y(), 1), &fx, &fy);
    const Eigen::Vector2d residual(fx.a - xd, fy.a - yd);
    if (!residual.allFinite()) return std::nullopt;
    if (residual.norm() < kUndistortTolerance) return xy;
    Eigen::Matrix2d jacobian;
    jacobian << fx.v[0], fx.v[1], fy.v[0], fy.v[1];
    const double det = jacobian.determinant();
    if (!(std::abs(det) > 1e-12)) return std::nullopt;  // fold of the polynomial
    xy -= jacobian.inverse() * residual;
  }
  return std::nullopt;
}

std::optional<glc::Ray> TryPixelToRay(const Camera& camera, const Eigen::Vector2d& pixel) {
  const auto xy = PixelToNormalized(camera.intrinsics, pixel);
  if (!xy) return std::nullopt;
  const Eigen::Vector3d direction_in_cam = Eigen::Vector3d(xy->x(), xy->y(), 1.0).normalized();
  glc::Ray ray;
  ray.origin = camera.world_from_cam.translation();
  ray.direction = camera.world_from_cam.linear() * direction_in_cam;
  return ray;
}

glc::Ray PixelToRay(const Camera& camera, const Eigen::Vector2d& pixel) {
  auto ray = TryPixelToRay(camera, pixel);
  if (!ray) {
    std::ostringstream message;
    message << "pixel (" << pixel.x() << ", " << pixel.y()
            << ") lies where the lens distortion cannot be inverted";
    throw InputError(message.str());
  }
  return *ray;
}

std::optional<Eigen::Vector2d> ProjectToPixel(const Camera& camera,
                                              const Eigen::Vector3d& point_in_world) {
  const Eigen::Vector3d point_in_cam = camera.world_from_cam.inverse() * point_in_world;
  if (!(point_in_cam.z() > 0)) return std::nullopt;
  const auto k = PaddedDistortion(camera.intrinsics.distortion);
  const auto in = IntrinsicsArray(camera.intrinsics);
  Eigen::Vector2d pixel;
  CameraPointToPixel(in.data(), k.data(), point_in_cam.data(), pixel.data());
  if (!pixel.allFinite()) return std::nullopt;
  return pixel;
}

std::optional<Eigen::Vector2d> WorldToPixel(const Camera& camera,
                                            const Eigen::Vector3d& point_in_world) {
  const auto pixel = ProjectToPixel(camera, point_in_world);
  if (!pixel) return std::nullopt;
  if (!(pixel->x() >= -0.5 && pixel->x() <= camera.width - 0.5 && pixel->y() >= -0.5 &&
        pixel->y() <= camera.height - 0.5)) {
    return std::nullopt;
  }
  if (!camera.intrinsics.distortion.empty()) {
    // A point outside the lens's monotonic region can land inside the image;
    // the inverse then returns a different direction.
    const Eigen::Vector3d point_in_cam = camera.world_from_cam.inverse() * point_in_world;
    const Eigen::Vector2d xy = point_in_cam.head<2>() / point_in_cam.z();
    const auto back = PixelToNormalized(camera.intrinsics, *pixel);
    if (!back || (*back - xy).norm() > kFoldTolerance * (1 + xy.norm())) return std::nullopt;
  }
  return pixel;
}

cv::Matx33d CameraMatrix(const Intrinsics& in) {
  return cv::Matx33d(in.fx, in.skew, in.cx, 0, in.fy, in.cy, 0, 0, 1);
}

UndistortionMaps ComputeUndistortionMaps(const Camera& camera) {
  RAYSPACE_CHECK(camera.width > 0 && camera.height > 0);
  UndistortionMaps maps;
  maps.undistorted = camera;
  maps.undistorted.intrinsics.distortion.clear();
  maps.map_x.create(camera.height, camera.width, CV_32FC1);
  maps.map_y.create(camera.height, camera.width, CV_32FC1);
  const auto k = PaddedDistortion(camera.intrinsics.distortion);
  const auto in = IntrinsicsArray(camera.intrinsics);
  const Intrinsics& un = maps.undistorted.intrinsics;
  cv::parallel_for_(cv::Range(0, camera.height), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      float* mx = maps.map_x.ptr<float>(v);
      float* my = maps.map_y.ptr<float>(v);
      for (int u = 0; u < camera.width; ++u) {
        // Undistorted pixel -> ray (no distortion: closed form) -> distorted pixel.
        const double y = (v - un.cy) / un.fy;
        const double x = (u - un.cx - un.skew * y) / un.fx;
        const double point[3] = {x, y, 1.0};
        double pixel[2];
        CameraPointToPixel(in.data(), k.data(), point, pixel);
        mx[u] = static_cast<float>(pixel[0]);
        my[u] = static_cast<float>(pixel[1]);
      }
    }
  });
  return maps;
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& center, const Eigen::Vector3d& optical_axis,
                         const Eigen::Vector3d& up) {
  const double axis_norm = optical_axis.norm();
  if (!(axis_norm > 0) || !std::isfinite(axis_norm)) {
    throw InputError("look-at: the optical axis is zero or not finite");
  }
  const Eigen::Vector3d z = optical_axis / axis_norm;
  const Eigen::Vector3d x_unnormalised = z.cross(up.normalized());
  if (!(x_unnormalised.norm() > 1e-9)) {
    throw InputError("look-at: the optical axis is parallel to the up direction");
  }
  const Eigen::Vector3d x = x_unnormalised.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  world_from_cam.linear().col(0) = x;
  world_from_cam.linear().col(1) = y;
  world_from_cam.linear().col(2) = z;
  world_from_cam.translation() = center;
  return world_from_cam;
}

Eigen::Vector2d FromCornerPixelConvention(const Eigen::Vector2d& pixel_corner_origin) {
  return pixel_corner_origin - Eigen::Vector2d(0.5, 0.5);
}

Eigen::Vector2d ToCornerPixelConvention(const Eigen::Vector2d& pixel) {
  return pixel + Eigen::Vector2d(0.5, 0.5);
}

double FocalFromHorizontalFov(int width, double fov_rad) {
  if (!(fov_rad > 0 && fov_rad < M_PI)) {
    throw InputError("field of view: expected 0 < fov < 180 degrees");
  }
  return 0.5 * width / std::tan(0.5 * fov_rad);
}

}  // namespace rayspace::calib

// Pinhole camera with OpenCV's lens distortion model, and its pose in the world.
//
// Conventions (the same everywhere in rayspace):
//  - Pixel coordinates: the centre of the top-left pixel is (0,0) (OpenCV). The
//    image covers [-0.5, width-0.5] x [-0.5, height-0.5]. u grows to the right,
//    v grows downwards. (COLMAP puts that centre at (0.5,0.5); the importers
//    convert, see calib/colmap.h.)
//  - Camera frame: x right, y down, z forward (the optical axis), metres.
//  - world_from_cam maps camera coordinates to world coordinates:
//    p_world = world_from_cam * p_cam. Its translation is the camera centre.
//  - World frame: right-handed, metres, z up.
//
// Projection of a point p_cam = (X, Y, Z), Z > 0 (OpenCV's model):
//    x = X/Z, y = Y/Z, r2 = x^2 + y^2
//    radial = (1 + k1 r2 + k2 r2^2 + k3 r2^3) / (1 + k4 r2 + k5 r2^2 + k6 r2^3)
//    xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
//    yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y
//    u = fx xd + skew yd + cx,   v = fy yd + cy
// Distortion coefficients are in OpenCV order: k1 k2 p1 p2 [k3 [k4 k5 k6]], i.e. a
// vector of 0, 4, 5 or 8 numbers (missing ones are zero).
//
// The formulas are written once, as templates on the scalar type, so Ceres cost
// functors can call them with Jets; the double versions call the templates.
#pragma once

#include <array>
#include <cmath>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "glc/ray.h"

namespace rayspace::calib {

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0, skew = 0;  // pixels
  std::vector<double> distortion;  // OpenCV order k1 k2 p1 p2 [k3 [k4 k5 k6]]: 0, 4, 5 or 8
};

struct Camera {
  int width = 0, height = 0;  // pixels
  Intrinsics intrinsics;
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
};

// Number of distortion coefficients the model understands.
inline constexpr int kMaxDistortion = 8;

// The 8 coefficients k1 k2 p1 p2 k3 k4 k5 k6 (zero-padded). Throws InputError if
// `distortion` has a size other than 0, 4, 5 or 8.
std::array<double, kMaxDistortion> PaddedDistortion(const std::vector<double>& distortion);

// --- The model, templated on the scalar (Ceres-ready) ------------------------

// Applies the distortion to normalised image coordinates (x, y) = (X/Z, Y/Z).
// `k` holds k1 k2 p1 p2 k3 k4 k5 k6.
template <typename T>
void DistortNormalized(const T* k, const T& x, const T& y, T* xd, T* yd) {
  const T x2 = x * x, y2 = y * y, xy = x * y;
  const T r2 = x2 + y2;
  const T r4 = r2 * r2, r6 = r4 * r2;
  const T radial =
      (T(1) + k[0] * r2 + k[1] * r4 + k[4] * r6) / (T(1) + k[5] * r2 + k[6] * r4 + k[7] * r6);
  *xd = x * radial + T(2) * k[2] * xy + k[3] * (r2 + T(2) * x2);
  *yd = y * radial + k[2] * (r2 + T(2) * y2) + T(2) * k[3] * xy;
}

// Camera-frame point -> pixel. `intrinsics` = fx fy cx cy skew, `k` as above.
// The caller ensures point_in_cam[2] > 0.
template <typename T>
void CameraPointToPixel(const T* intrinsics, const T* k, const T* point_in_cam, T* pixel) {
  const T x = point_in_cam[0] / point_in_cam[2];
  const T y = point_in_cam[1] / point_in_cam[2];
  T xd, yd;
  DistortNormalized(k, x, y, &xd, &yd);
  pixel[0] = intrinsics[0] * xd + intrinsics[4] * yd + intrinsics[2];
  pixel[1] = intrinsics[1] * yd + intrinsics[3];
}

// --- Double-precision API ----------------------------------------------------

// Camera centre in the world (the translation of world_from_cam).
Eigen::Vector3d CameraCenter(const Camera& camera);

// Optical axis (camera +z) in the world, unit length.
Eigen::Vector3d OpticalAxis(const Camera& camera);

// Normalised undistorted coordinates (X/Z, Y/Z) -> pixel.
Eigen::Vector2d NormalizedToPixel(const Intrinsics& intrinsics, const Eigen::Vector2d& xy);

// Pixel -> normalised undistorted coordinates (X/Z, Y/Z), inverting the
// distortion by Newton iteration started at the distorted coordinates.
// Converges to |distort(xy) - xy_d| < 1e-12 (normalised units, i.e. < 1e-9 px for
// focal lengths below 1000 px); none if it does not (the pixel lies where the
// distortion polynomial folds over, far outside any real lens's field).
std::optional<Eigen::Vector2d> PixelToNormalized(const Intrinsics& intrinsics,
                                                 const Eigen::Vector2d& pixel);

// World ray through `pixel`: origin at the camera centre, unit direction.
// TryPixelToRay gives none where PixelToNormalized does; PixelToRay throws
// InputError there (naming the pixel).
std::optional<glc::Ray> TryPixelToRay(const Camera& camera, const Eigen::Vector2d& pixel);
glc::Ray PixelToRay(const Camera& camera, const Eigen::Vector2d& pixel);

// World point -> pixel. None if the point is behind the camera (z_cam <= 0).
// No image-bounds check.
std::optional<Eigen::Vector2d> ProjectToPixel(const Camera& camera,
                                              const Eigen::Vector3d& point_in_world);

// World point -> pixel. None if behind the camera, if the pixel is outside the
// image [-0.5, width-0.5] x [-0.5, height-0.5], or (with distortion) if the
// point is outside the region where the distortion is invertible (there the
// polynomial folds back and would put far-off points inside the image).
std::optional<Eigen::Vector2d> WorldToPixel(const Camera& camera,
                                            const Eigen::Vector3d& point_in_world);

// OpenCV 3x3 camera matrix [fx skew cx; 0 fy cy; 0 0 1] and distortion row.
cv::Matx33d CameraMatrix(const Intrinsics& intrinsics);

// Maps for cv::remap that turn an image of `camera` into the image of the same
// camera without distortion (same fx fy cx cy skew, same size, same pose):
// undistorted(u,v) = distorted(map_x(u,v), map_y(u,v)). Computed with the model
// above (skew included); equals cv::initUndistortRectifyMap for zero skew.
struct UndistortionMaps {
  cv::Mat map_x, map_y;  // CV_32FC1, height x width
  Camera undistorted;    // the camera of the output image
};
UndistortionMaps ComputeUndistortionMaps(const Camera& camera);

// Builds world_from_cam from a camera centre and its optical axis and the
// world's up direction: camera x = normalize(axis x up), y = axis x x (so image
// "down" points away from `up`). Throws InputError if axis is (nearly) parallel
// to up or zero.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& center, const Eigen::Vector3d& optical_axis,
                         const Eigen::Vector3d& up);

// Pixel-centre conventions. COLMAP (and NeRF tools derived from it) put the
// centre of the top-left pixel at (0.5, 0.5); rayspace and OpenCV at (0, 0).
// Every importer converts through these two functions and nowhere else:
// rayspace = corner-convention - (0.5, 0.5).
Eigen::Vector2d FromCornerPixelConvention(const Eigen::Vector2d& pixel_corner_origin);
Eigen::Vector2d ToCornerPixelConvention(const Eigen::Vector2d& pixel);

// Camera matrix focal length for a horizontal field of view: fx = width/2 / tan(fov/2).
double FocalFromHorizontalFov(int width, double fov_rad);

}  // namespace rayspace::calib

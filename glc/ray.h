// World rays and the two-plane parametrization (2PP) of the paper (section 3).
//
// A TwoPlaneFrame is a rigid frame plus a plane spacing. In frame coordinates
// (world_from_frame^-1 * p, divided by the spacing) the uv plane is z = 0 and the
// st plane is z = 1; the frame's z axis is the planes' normal. A ray (s,t,u,v)
// passes through (u,v,0) and (s,t,1) in frame coordinates, so its direction in the
// frame is (s-u, t-v, 1) and its point at frame depth z is (u + z(s-u), v + z(t-v)).
#pragma once

#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rayspace::glc {

// A world ray: origin and direction in world coordinates (metres). The direction
// need not be unit length but must be non-zero.
struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
};

// 2PP: uv plane z=0, st plane z=1 in frame coordinates.
struct TwoPlaneFrame {
  Eigen::Isometry3d world_from_frame = Eigen::Isometry3d::Identity();  // rigid; z = normal
  double spacing = 1.0;  // world distance between the two planes (> 0)
};

// A ray is "nearly parallel" to the planes when |cos(angle to the normal)| is below
// this. Reason: the uv intersection then lies more than 1e5 ray lengths away from
// the origin, so rounding of the origin is amplified by 1e5 and would reach the
// 1e-9 relative tolerance that classification decides with.
inline constexpr double kMinNormalCosine = 1e-5;

// A frame whose normal (frame z axis) is `normal` (any length, non-zero) and whose
// uv plane passes through `origin_in_world`; the in-plane axes are chosen
// deterministically from the normal. Throws InputError for a zero or non-finite
// normal.
TwoPlaneFrame MakeTwoPlaneFrame(const Eigen::Vector3d& normal,
                                const Eigen::Vector3d& origin_in_world, double spacing = 1.0);

// Frame coordinates (divided by the spacing) of a world point, and back.
Eigen::Vector3d FrameFromWorld(const TwoPlaneFrame& frame, const Eigen::Vector3d& p_world);
Eigen::Vector3d WorldFromFrame(const TwoPlaneFrame& frame, const Eigen::Vector3d& p_frame);

// (s,t,u,v) of a world ray. None if the ray is (nearly) parallel to the planes
// (|cos| < kMinNormalCosine), has a zero direction, or is not finite.
std::optional<Eigen::Vector4d> TryToTwoPlane(const TwoPlaneFrame& frame, const Ray& ray);
// As TryToTwoPlane, but throws InputError("ray is (nearly) parallel to the
// two-plane parametrization's planes ...") instead of returning none.
Eigen::Vector4d ToTwoPlane(const TwoPlaneFrame& frame, const Ray& ray);

// The world ray of (s,t,u,v): origin on the uv plane, direction = st point - uv
// point (world, length = spacing * |(s-u, t-v, 1)|).
Ray FromTwoPlane(const TwoPlaneFrame& frame, const Eigen::Vector4d& stuv);

}  // namespace rayspace::glc

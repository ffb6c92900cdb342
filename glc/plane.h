// A plane in world coordinates (a point on it and a unit normal) and the
// intersection of rays with it: the light field's proxy plane and the scene's
// dominant surface, in any orientation (no axis is assumed to be "up").
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "glc/ray.h"

namespace rayspace::glc {

struct Plane {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit
};

// The plane z = z (the layout's "plane_z" shorthand).
inline Plane PlaneAtZ(double z) { return {Eigen::Vector3d(0, 0, z), Eigen::Vector3d::UnitZ()}; }

// Signed distance of x from the plane (positive on the normal's side).
inline double SignedDistance(const Plane& plane, const Eigen::Vector3d& x) {
  return plane.normal.dot(x - plane.point);
}

// Ray parameter t of origin + t direction on the plane; -1 when the ray is
// parallel to it (|normal . direction| <= 1e-12 |direction|). Negative t means
// the plane is behind the origin.
inline double PlaneRayParameter(const Plane& plane, const Eigen::Vector3d& origin,
                                const Eigen::Vector3d& direction) {
  const double along = plane.normal.dot(direction);
  if (!(std::abs(along) > 1e-12 * direction.norm())) return -1;
  return plane.normal.dot(plane.point - origin) / along;
}

// Two unit vectors spanning the plane (with the normal a right-handed basis),
// chosen deterministically from the normal.
inline void PlaneBasis(const Eigen::Vector3d& normal, Eigen::Vector3d* e1, Eigen::Vector3d* e2) {
  const Eigen::Vector3d helper =
      std::abs(normal.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  *e1 = (helper - helper.dot(normal) * normal).normalized();
  *e2 = normal.cross(*e1);
}

}  // namespace rayspace::glc

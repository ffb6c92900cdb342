// Projection of a 3D point into a GLC (paper section 3; DESIGN.md "Projection").
#pragma once

#include <optional>

#include <Eigen/Core>

#include "glc/glc.h"

namespace rayspace::glc {

struct Projection {
  double a = 0, b = 0;  // the ray is RayAt(glc, a, b)
  Ray ray;              // FromTwoPlane(glc.frame, RayAt(glc, a, b))
};

// The unique ray of the GLC through `point_in_world`: at the point's frame depth z
// the generators cross the plane z in a triangle q1 q2 q3, and the point's
// barycentric coordinates (a, b, 1-a-b) in it are found by a 2x2 solve. None when
// that triangle is degenerate (relative area below kProjectTolerance): the point
// lies at the depth of a slit or centre (on the singular set, or a point at that
// depth no ray reaches), or the GLC is EPI.
inline constexpr double kProjectTolerance = 1e-12;
std::optional<Projection> Project(const Glc& glc, const Eigen::Vector3d& point_in_world);

}  // namespace rayspace::glc

#include "glc/project.h"

#include <cmath>

namespace rayspace::glc {

std::optional<Projection> Project(const Glc& glc, const Eigen::Vector3d& point_in_world) {
  if (!point_in_world.allFinite()) return std::nullopt;
  const Eigen::Vector3d p = FrameFromWorld(glc.frame, point_in_world);
  const double z = p.z();
  // Generator i crosses the plane at depth z in q_i = uv_i + z (st_i - uv_i).
  std::array<Eigen::Vector2d, 3> q;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector4d& r = glc.rays[i];
    q[i] = r.tail<2>() + z * (r.head<2>() - r.tail<2>());
  }
  // a (q1 - q3) + b (q2 - q3) = p - q3.
  Eigen::Matrix2d edges;
  edges.col(0) = q[0] - q[2];
  edges.col(1) = q[1] - q[2];
  const double det = edges.determinant();
  // Size reference: the triangle at depth z and at the two planes, so that a triangle
  // that collapsed to a point (a pinhole's centre) is not judged against itself.
  Eigen::Matrix2d uv_edges, st_edges;
  for (int c = 0; c < 2; ++c) {
    uv_edges.col(c) = glc.rays[c].tail<2>() - glc.rays[2].tail<2>();
    st_edges.col(c) = glc.rays[c].head<2>() - glc.rays[2].head<2>();
  }
  const double size = edges.squaredNorm() + uv_edges.squaredNorm() + st_edges.squaredNorm();
  // A triangle whose area is below kProjectTolerance of that squared size is a
  // segment or a point: the depth of a slit or centre.
  if (!(std::abs(det) > kProjectTolerance * size)) return std::nullopt;
  const Eigen::Vector2d rhs = p.head<2>() - q[2];
  const double a = (rhs.x() * edges(1, 1) - rhs.y() * edges(0, 1)) / det;
  const double b = (edges(0, 0) * rhs.y() - edges(1, 0) * rhs.x()) / det;
  if (!std::isfinite(a) || !std::isfinite(b)) return std::nullopt;
  Projection projection;
  projection.a = a;
  projection.b = b;
  projection.ray = FromTwoPlane(glc.frame, RayAt(glc, a, b));
  return projection;
}

}  // namespace rayspace::glc

#include "glc/project.h"

#include <cmath>

#include <Eigen/Geometry>

namespace rayspace::glc {
namespace {

// Generator i crosses the plane at frame depth z in q_i = uv_i + z (st_i - uv_i).
std::array<Eigen::Vector2d, 3> TriangleAtDepth(const Glc& glc, double z) {
  std::array<Eigen::Vector2d, 3> q;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector4d& r = glc.rays[i];
    q[i] = r.tail<2>() + z * (r.head<2>() - r.tail<2>());
  }
  return q;
}

// Squared size of the generator triangles on both planes.
double PlaneTrianglesSquaredSize(const Glc& glc) {
  double size = 0;
  for (int c = 0; c < 2; ++c) {
    size += (glc.rays[c].tail<2>() - glc.rays[2].tail<2>()).squaredNorm();
    size += (glc.rays[c].head<2>() - glc.rays[2].head<2>()).squaredNorm();
  }
  return size;
}

double DistanceToLine(const Eigen::Vector3d& p, const Line& line) {
  const Eigen::Vector3d d = line.direction.normalized();
  const Eigen::Vector3d w = p - line.point;
  return (w - w.dot(d) * d).norm();
}

// Distance (frame units) from a frame point to the plane that holds all rays of an
// EPI: the plane through the six plane crossings of the generators.
double DistanceToEpiPlane(const Glc& glc, const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 6, 3> points;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector4d& r = glc.rays[i];
    points.row(2 * i) << r(2), r(3), 0.0;
    points.row(2 * i + 1) << r(0), r(1), 1.0;
  }
  const Eigen::RowVector3d centroid = points.colwise().mean();
  const Eigen::Matrix3d scatter =
      (points.rowwise() - centroid).transpose() * (points.rowwise() - centroid);
  // The normal: the eigenvector of the smallest eigenvalue of the scatter matrix.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double best = -1;
  // Cross products of the scatter's rows span the null direction; take the longest
  // (stable for a rank-2 scatter, no iterative solver needed).
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      const Eigen::Vector3d n = scatter.row(i).transpose().cross(scatter.row(j).transpose());
      if (n.squaredNorm() > best) {
        best = n.squaredNorm();
        normal = n;
      }
    }
  }
  if (!(best > 0)) return 0.0;  // all crossings collinear: no plane to be off
  return std::abs((p - centroid.transpose()).dot(normal.normalized()));
}

}  // namespace

std::optional<Projection> Project(const Glc& glc, const Eigen::Vector3d& point_in_world) {
  if (!point_in_world.allFinite()) return std::nullopt;
  const Eigen::Vector3d p = FrameFromWorld(glc.frame, point_in_world);
  const std::array<Eigen::Vector2d, 3> q = TriangleAtDepth(glc, p.z());
  // a (q1 - q3) + b (q2 - q3) = p - q3.
  Eigen::Matrix2d edges;
  edges.col(0) = q[0] - q[2];
  edges.col(1) = q[1] - q[2];
  const double det = edges.determinant();
  // Two ways the triangle degenerates: it collapses to a point (a pinhole's centre
  // depth; judged against the triangles on the two planes, since the triangle
  // near a centre is a small but well-shaped copy of them), or it flattens to a
  // segment (a slit's depth, EPI; judged by its own shape, area / squared size).
  const double edges_size = edges.squaredNorm();
  const double planes_size = PlaneTrianglesSquaredSize(glc);
  if (!(edges_size > kProjectTolerance * kProjectTolerance * planes_size)) return std::nullopt;
  if (!(std::abs(det) > kProjectTolerance * edges_size)) return std::nullopt;
  const Eigen::Vector2d rhs = p.head<2>() - q[2];
  auto solve = [&](const Eigen::Vector2d& r) {
    return Eigen::Vector2d((r.x() * edges(1, 1) - r.y() * edges(0, 1)) / det,
                           (edges(0, 0) * r.y() - edges(1, 0) * r.x()) / det);
  };
  Eigen::Vector2d ab = solve(rhs);
  // One step of refinement: near a slit's depth the system is ill-conditioned and
  // Cramer's rule alone leaves a residual (the ray missing the point) of the
  // order of the condition number times the rounding.
  ab += solve(rhs - edges * ab);
  const double a = ab.x(), b = ab.y();
  if (!std::isfinite(a) || !std::isfinite(b)) return std::nullopt;
  Projection projection;
  projection.a = a;
  projection.b = b;
  projection.ray = FromTwoPlane(glc.frame, RayAt(glc, a, b));
  return projection;
}

PointProjection ProjectPoint(const Glc& glc, const Classification& classification,
                             const Eigen::Vector3d& point_in_world) {
  PointProjection result;
  if (!point_in_world.allFinite()) return result;
  const Eigen::Vector3d p = FrameFromWorld(glc.frame, point_in_world);
  const std::array<Eigen::Vector2d, 3> q = TriangleAtDepth(glc, p.z());
  const Eigen::Vector2d centroid = (q[0] + q[1] + q[2]) / 3.0;
  double depth_size = 0;
  for (int c = 0; c < 2; ++c) depth_size += (q[c] - q[2]).squaredNorm();
  const double scale =
      std::sqrt(depth_size + PlaneTrianglesSquaredSize(glc)) + (p.head<2>() - centroid).norm();
  const double tolerance = kSingularTolerance * scale;  // frame units
  const double world_tolerance = tolerance * glc.frame.spacing;

  auto singular = [&](SingularSet set, int slit) {
    result.status = PointStatus::kSingular;
    result.singular = set;
    result.slit = slit;
    return result;
  };
  if (classification.type == GlcType::kEpi) {
    if (DistanceToEpiPlane(glc, p) <= tolerance) return singular(SingularSet::kEpiPlane, -1);
    return result;  // off the plane of every ray
  }
  if (classification.center &&
      (point_in_world - *classification.center).norm() <= world_tolerance) {
    return singular(SingularSet::kCenter, -1);
  }
  for (size_t i = 0; i < classification.slits.size(); ++i) {
    if (DistanceToLine(point_in_world, classification.slits[i]) <= world_tolerance) {
      return singular(SingularSet::kSlit, static_cast<int>(i));
    }
  }
  const std::optional<Projection> projection = Project(glc, point_in_world);
  if (!projection) return result;
  // |cos| of the ray's angle to the normal, in frame coordinates: 1 / |(s-u, t-v, 1)|.
  const Eigen::Vector4d stuv = RayAt(glc, projection->a, projection->b);
  const Eigen::Vector2d slope = stuv.head<2>() - stuv.tail<2>();
  if (!(1.0 / std::sqrt(1.0 + slope.squaredNorm()) >= kMinNormalCosine)) return result;
  result.status = PointStatus::kUnique;
  result.projection = *projection;
  return result;
}

}  // namespace rayspace::glc

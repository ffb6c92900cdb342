// Helpers for the glc tests: GLCs built from their geometry or from the affine
// direction field M (never from the determinant formulas under test), rigid
// motions, scalings and plane shifts.
#pragma once

#include <cmath>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "glc/classify.h"
#include "glc/glc.h"
#include "glc/ray.h"

namespace rayspace::glc::testing {

// A GLC in the identity frame whose slopes are (s-u, t-v) = M (u,v) + b at the
// given uv points: the type is the eigenstructure of M (DESIGN.md).
inline Glc GlcFromField(const Eigen::Matrix2d& m, const Eigen::Vector2d& b,
                        const std::array<Eigen::Vector2d, 3>& uv) {
  Glc glc;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d slope = m * uv[i] + b;
    glc.rays[i] << uv[i] + slope, uv[i];
  }
  return glc;
}

// A GLC from three world rays in a frame with the given normal through `origin`.
inline Glc GlcFromWorld(const std::array<Ray, 3>& rays, const Eigen::Vector3d& normal,
                        const Eigen::Vector3d& origin = Eigen::Vector3d::Zero(),
                        double spacing = 1.0) {
  Glc glc;
  glc.frame = MakeTwoPlaneFrame(normal, origin, spacing);
  for (int i = 0; i < 3; ++i) glc.rays[i] = ToTwoPlane(glc.frame, rays[i]);
  return glc;
}

inline std::array<Ray, 3> WorldRays(const Glc& glc) {
  std::array<Ray, 3> rays;
  for (int i = 0; i < 3; ++i) rays[i] = FromTwoPlane(glc.frame, glc.rays[i]);
  return rays;
}

// A similarity x -> scale * (R x + t).
struct Similarity {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  double scale = 1.0;
  Eigen::Vector3d Point(const Eigen::Vector3d& p) const {
    return scale * (rotation * p + translation);
  }
  Eigen::Vector3d Vector(const Eigen::Vector3d& v) const { return scale * (rotation * v); }
};

inline Eigen::Matrix3d RandomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized().toRotationMatrix();
}

inline Similarity RandomSimilarity(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> offset(-10.0, 10.0);
  Similarity s;
  s.rotation = RandomRotation(rng);
  s.translation = Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
  s.scale = scale;
  return s;
}

// Applies the similarity to the rays and to the planes (normal rotated with them);
// the uv plane moves with the frame origin, the spacing scales.
inline Glc Transformed(const Glc& glc, const Similarity& s) {
  std::array<Ray, 3> rays = WorldRays(glc);
  for (Ray& r : rays) {
    r.origin = s.Point(r.origin);
    r.direction = s.Vector(r.direction);
  }
  const Eigen::Vector3d normal = s.rotation * glc.frame.world_from_frame.linear().col(2);
  const Eigen::Vector3d origin = s.Point(glc.frame.world_from_frame.translation());
  return GlcFromWorld(rays, normal, origin, glc.frame.spacing * s.scale);
}

// Same world rays, planes moved along the normal by `shift` (world) and re-spaced.
inline Glc PlanesShifted(const Glc& glc, double shift, double spacing) {
  const Eigen::Vector3d normal = glc.frame.world_from_frame.linear().col(2);
  return GlcFromWorld(WorldRays(glc), normal,
                      glc.frame.world_from_frame.translation() + shift * normal, spacing);
}

inline Glc Permuted(const Glc& glc, int a, int b, int c) {
  Glc out = glc;
  out.rays = {glc.rays[a], glc.rays[b], glc.rays[c]};
  return out;
}

// Distance from a point to a world ray's line.
inline double PointLineDistance(const Eigen::Vector3d& p, const Ray& ray) {
  const Eigen::Vector3d d = ray.direction.normalized();
  const Eigen::Vector3d w = p - ray.origin;
  return (w - w.dot(d) * d).norm();
}

// Distance between two lines (0 when they meet; parallel lines: their distance).
inline double LineLineDistance(const Eigen::Vector3d& p1, const Eigen::Vector3d& d1,
                               const Eigen::Vector3d& p2, const Eigen::Vector3d& d2) {
  const Eigen::Vector3d n = d1.cross(d2);
  const double nn = n.norm();
  if (nn < 1e-12 * d1.norm() * d2.norm()) {
    Ray r{p1, d1};
    return PointLineDistance(p2, r);
  }
  return std::abs((p2 - p1).dot(n)) / nn;
}

}  // namespace rayspace::glc::testing

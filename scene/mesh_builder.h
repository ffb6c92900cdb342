// Mesh construction helpers for the built-in scenes (internal to scene/).
//
// Every builder appends triangles with counter-clockwise winding seen from
// outside and uv coordinates in metres (so procedural pattern periods are metric),
// unless stated otherwise.
#pragma once

#include <cstdint>
#include <functional>

#include <Eigen/Core>

#include "scene/scene.h"

namespace rayspace::scene::internal {

// A portable, seeded random stream (SplitMix64). Unlike std:: distributions its
// numbers are the same on every platform and standard library.
class SceneRng {
 public:
  explicit SceneRng(uint64_t seed) : state_(seed) {}
  uint64_t Next();
  double Uniform();                      // [0, 1)
  double Uniform(double lo, double hi);  // [lo, hi)
  int Int(int lo, int hi);               // [lo, hi]

 private:
  uint64_t state_;
};

// Quad p0 p1 p2 p3 (counter-clockwise) with uvs.
void AddQuad(Mesh& mesh, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
             const Eigen::Vector3d& p2, const Eigen::Vector3d& p3, const Eigen::Vector2d& uv0,
             const Eigen::Vector2d& uv1, const Eigen::Vector2d& uv2, const Eigen::Vector2d& uv3);

// Axis-aligned box from `lo` to `hi`: four walls into `walls` (u = distance along
// the perimeter starting at the lo corner, v = z), the top into `roof` (uv = x, y).
// No bottom face. If `roof` is null the top goes into `walls`.
void AddBox(Mesh& walls, Mesh* roof, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

// A parametric surface f(s, t), s, t in [0, 1], sampled on an (ns+1) x (nt+1)
// grid; uv = (s * u_scale, t * v_scale). Triangles wind counter-clockwise with
// respect to the normal df/ds x df/dt.
void AddParametric(Mesh& mesh, const std::function<Eigen::Vector3d(double, double)>& f, int ns,
                   int nt, double u_scale, double v_scale);

// Ellipsoid with semi-axes `radii` along x, y, z; s = longitude, t = latitude
// (south to north), outward normals.
void AddEllipsoid(Mesh& mesh, const Eigen::Vector3d& center, const Eigen::Vector3d& radii,
                  int segments, int rings);

// Tube around a centre curve c(t) with radius r(t), t in [0,1], capped with a
// cone-free flat end only if `cap` (the ends are closed by shrinking the radius
// to zero otherwise, so pass r(0) = r(1) = 0 for closed ends).
void AddTube(Mesh& mesh, const std::function<Eigen::Vector3d(double)>& center,
             const std::function<double(double)>& radius, int segments, int steps);

// Vertical cylinder around (cx, cy) of `radius` from z0 to z1: side (u = arc
// length, v = z) and top disc (uv = x, y).
void AddCylinder(Mesh& side, Mesh* top, const Eigen::Vector2d& center, double radius, double z0,
                 double z1, int segments);

// Bicubic Bezier patch with 4x4 control points (row-major: control[4 i + j] is
// row i along s, column j along t), tessellated n x n.
void AddBezierPatch(Mesh& mesh, const std::array<Eigen::Vector3d, 16>& control, int n,
                    const std::function<Eigen::Vector2d(const Eigen::Vector3d&)>& uv_of_point);

}  // namespace rayspace::scene::internal

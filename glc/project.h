// Projection of a 3D point into a GLC (paper section 3; DESIGN.md "Projection").
#pragma once

#include <optional>

#include <Eigen/Core>

#include "glc/classify.h"
#include "glc/glc.h"

namespace rayspace::glc {

struct Projection {
  double a = 0, b = 0;  // the ray is RayAt(glc, a, b)
  Ray ray;              // FromTwoPlane(glc.frame, RayAt(glc, a, b))
};

// The unique ray of the GLC through `point_in_world`: at the point's frame depth z
// the generators cross the plane z in a triangle q1 q2 q3, and the point's
// barycentric coordinates (a, b, 1-a-b) in it are found by a 2x2 solve. None when
// that triangle is degenerate: collapsed to a point (its size below
// kProjectTolerance of the generator triangles on the two planes: a centre's
// depth) or flat (area below kProjectTolerance of its squared size: a slit's
// depth, or an EPI). The point then lies on the singular set, or at a singular
// depth where no ray reaches it. Near a slit's depth (a, b) are conditioned as
// 1 / distance (1 / distance^2 for a pencil's double root); near a centre's depth
// the triangle is a scaled copy and stays well conditioned.
inline constexpr double kProjectTolerance = 1e-12;
std::optional<Projection> Project(const Glc& glc, const Eigen::Vector3d& point_in_world);

// What a point is to a GLC (the `rayspace glc project` answer).
enum class PointStatus {
  kUnique,    // exactly one ray of the GLC passes through the point
  kSingular,  // the point lies on the singular set: many rays pass through it
  kNoRay,     // no ray of the GLC passes through it
};
enum class SingularSet { kNone, kCenter, kSlit, kEpiPlane };

struct PointProjection {
  PointStatus status = PointStatus::kNoRay;
  Projection projection;                      // kUnique only
  SingularSet singular = SingularSet::kNone;  // kSingular only
  int slit = -1;                              // kSlit: index into Classification::slits
};

// Distances to the singular set are judged against this times the point's scale:
// the generator triangles on both planes and at the point's depth, plus the point's
// distance from the generators' centroid at its depth (frame units). Reason: the
// tolerance classification decides with; the singular geometry Classify reports
// is accurate to far better than this.
inline constexpr double kSingularTolerance = 1e-9;

// The point's relation to the GLC, in this order:
//  - on the singular set of `classification` (which must be Classify(glc)): the
//    pinhole's centre, a slit (xslit, pushbroom, pencil), or the plane of an EPI:
//    kSingular, every ray through that point or line (a fan, a pencil of the plane)
//    belongs to the GLC;
//  - off an EPI's plane: kNoRay;
//  - Project() gives no ray (the point is at the depth of a slit or centre but not
//    on it: the rays there all pass through the slit/centre), or the ray it gives is
//    (nearly) parallel to the planes (|cos| to the normal < kMinNormalCosine, the
//    limit every 2PP ray in rayspace obeys): kNoRay;
//  - otherwise kUnique with Project()'s (a, b) and ray.
// Orthographic, twisted orthographic and bilinear GLCs have no singular set: every
// point is kUnique (a pushbroom's second slit is at infinity).
PointProjection ProjectPoint(const Glc& glc, const Classification& classification,
                             const Eigen::Vector3d& point_in_world);

}  // namespace rayspace::glc

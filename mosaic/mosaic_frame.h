// The mosaic's one TwoPlaneFrame (DESIGN.md "Ray space"): every vertex ray of a
// RayMesh is (s,t,u,v) in it, so neighbouring triangles interpolate their shared
// edge identically (C0).
//
// Choice from the rays (no explicit "frame" in the layout): the fragments'
// representative rays (crop corners and centroid; GLC generators) give
//   normal  = normalize(sum of unit directions)       (frame z, towards the st plane)
//   origin  = mean of the ray origins                  (on the uv plane)
//   spacing = distance along the normal from the origin to the proxy plane
//             z = radiance.plane_z if it lies ahead (> 0), else the RMS spread of
//             the origins, else 1 (the GLCs do not depend on it; it sets the scale
//             of the s,t numbers to the scene's).
// Conditioning: every representative ray must make an angle of at most
// kMaxRayAngleDeg with the normal (explicit frames included); otherwise the
// fragment is reported (InputError naming the layout and fragments[i]). A ray at
// 90 degrees has no (s,t,u,v); near it, rounding is amplified without bound.
#pragma once

#include <vector>

#include "glc/ray.h"
#include "mosaic/fragment.h"
#include "mosaic/layout.h"

namespace rayspace::mosaic {

inline constexpr double kMaxRayAngleDeg = 85.0;

glc::TwoPlaneFrame ChooseFrame(const Layout& layout, const std::vector<Fragment>& fragments);

}  // namespace rayspace::mosaic

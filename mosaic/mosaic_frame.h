// The mosaic's one TwoPlaneFrame (DESIGN.md "Ray space"): every vertex ray of a
// RayMesh is (s,t,u,v) in it, so neighbouring triangles interpolate their shared
// edge identically (C0).
//
// Choice (no explicit "frame" in the layout): the frame in which a single pinhole
// fragment renders as that pinhole's own image, and a compromise between them for
// several fragments:
//   normal  = normalize(sum_f area_f n_f), area_f = the fragment's placed crop area
//             (output pixels), n_f its preferred normal (PreferredNormal):
//             - a source view: its optical axis (the planes parallel to its image
//               plane: its rays are then affine in the pixel, so interpolating them
//               over a triangle reproduces the view exactly, without distortion);
//             - a GLC whose three generators meet in one point (a pinhole given as
//               rays): the normal in which its pixel grid is a square-pixel,
//               zero-skew camera (two conformality equations, Newton from the mean
//               generator direction; the image-plane normal of such a camera);
//             - any other GLC (pushbroom, cross-slit, ...): the mean of its
//               representative ray directions (crop corners and centroid).
//   origin  = mean of the representative ray origins    (on the uv plane)
//   spacing = distance along the normal from the origin to the proxy plane
//             (radiance.plane, any orientation) if it lies ahead (> 0), else the
//             RMS spread of the origins, else 1 (the GLCs do not depend on it; it
//             sets the scale of the s,t numbers to the scene's).
// Fragments that look every which way (|sum| < 0.1 sum area_f, a full turntable)
// have no common frame: InputError.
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

// The unit normal a fragment alone would choose (see above); zero if its
// representative directions cancel out.
Eigen::Vector3d PreferredNormal(const Fragment& fragment);

glc::TwoPlaneFrame ChooseFrame(const Layout& layout, const std::vector<Fragment>& fragments);

}  // namespace rayspace::mosaic

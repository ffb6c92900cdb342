// The scene's dominant surface as a plane, estimated from a sequence (the light
// field's default proxy plane and the surface layout generators project onto),
// for any world orientation: nothing here assumes that z is up.
//
// EstimateDominantPlane:
//  - Depth maps (views with a `depth`): up to 8 views spread over the sequence,
//    each sampled on a 32 x 32 grid of pixels, back-projected to world points
//    (z along the optical axis); a RANSAC plane (256 deterministic triples,
//    inlier distance 1% of the median depth) refined by least squares on its
//    inliers within 1, 1/4 and 1/16 of that distance. Used if at least 20% of
//    the points lie within 1% of the median depth of it.
//  - Else sparse points (Sequence::sparse_points, e.g. COLMAP's points3D): the
//    same RANSAC and refinement, the inlier distance 1% of the points' median
//    distance from the nearest camera centre; used on the same 20% rule.
//  - Cameras only, views that agree on a viewing direction (mean optical axis
//    of length >= 0.5, a flight): normal = minus the mean optical axis. The
//    plane passes through the point the optical axes converge to if they do
//    (least squares, well conditioned, in front of every view); else through
//    the world origin if every view looks at it from the front (the convention
//    of `rayspace synth` and of z = 0 ground); else at the distance where
//    consecutive views overlap by two thirds (3 * median baseline * fx / width
//    in front of the mean centre) — a guess, said in `note`.
//  - Cameras only, views all around (a turntable): normal = the turntable axis
//    (or the normal of the plane through the camera centres), through the
//    turntable centre (or the convergence point). The views look along such a
//    plane: a plane proxy sees little of it (see ViewsLookingAlong).
// The normal points towards the cameras' side. Deterministic.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "calib/sequence.h"
#include "glc/plane.h"

namespace rayspace::calib {

struct PlaneEstimate {
  glc::Plane plane;
  std::string source;          // "depth_maps", "sparse_points", "cameras", "turntable"
  std::string note;            // how it was found (one sentence, for reports)
  double inlier_fraction = 0;  // depth_maps: share of sampled points on the plane
};

// Throws InputError for a sequence without views or with an unreadable depth map
// (naming the file). use_scene_points = false: from the cameras only (no depth
// maps, no sparse points).
PlaneEstimate EstimateDominantPlane(const Sequence& sequence, bool use_scene_points = true);

// How far the scene lies from `plane`: the 99th percentile of the distance to it
// of the depth-map points EstimateDominantPlane samples, relative to their median
// depth (0 for flat ground on the plane). None without depth maps. Throws
// InputError for an unreadable depth map (naming the file).
std::optional<double> PlaneFlatness(const Sequence& sequence, const glc::Plane& plane);

// Views whose optical axis makes less than `max_angle_deg` with the plane (they
// look along it, or nearly: a plane proxy meets their rays at grazing angles or
// behind them), by index.
std::vector<int> ViewsLookingAlong(const Sequence& sequence, const glc::Plane& plane,
                                   double max_angle_deg = 15);

// "N of M views look along the proxy plane (point (..), normal (..)) ...: ..." or
// empty if none does. `what` names the plane in the sentence.
std::string LookingAlongWarning(const Sequence& sequence, const glc::Plane& plane,
                                const std::string& what);

}  // namespace rayspace::calib

// The depth range a view's plane sweep searches, and where it comes from.
//
// A range is [near, far] in metres of z along the reference camera's optical axis,
// 0 < near < far <= infinity; the sweep samples it uniformly in inverse depth
// (1/far .. 1/near), the quantity that is linear in image disparity.
//
// Sources, in the order EstimateDepth uses them:
//  1. the user's `--depth-range NEAR FAR` (checked by CheckUserDepthRange);
//  2. the cameras' shared frustum (SharedFrustum): the depths at which a
//     neighbour sees a useful part of the reference image at all; far is
//     infinite for views that look the same way;
//  3. narrowed to the scene by sparse 3D points (RangeFromPoints): points the
//     sequence carries, or the consistent depths of a coarse sweep over the
//     frustum range (see estimate.h).
#pragma once

#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "calib/camera.h"

namespace rayspace::depth {

struct DepthRange {
  double near = 0;
  double far = std::numeric_limits<double>::infinity();
  double InverseMin() const { return 1.0 / far; }  // 0 for an infinite far
  double InverseMax() const { return 1.0 / near; }
};

// Throws InputError("--depth-range: ...") unless 0 < near < far < infinity and both
// are finite numbers.
DepthRange CheckUserDepthRange(double near, double far);

// Share of a 9x9 grid of `ref` pixels whose points at depth z `other` sees
// (in front of it, inside its image) below which two views are said not to share
// the field of view at that depth.
inline constexpr double kMinFrustumOverlap = 0.25;

// The depths at which `other` sees at least kMinFrustumOverlap of `ref`'s image,
// searched on 96 depths log-spaced from 1e-3 to 1e5 baselines; far is infinite if
// the overlap still holds at the largest. None if it never does (no shared field
// of view) or the centres coincide (no baseline, no depth from parallax).
std::optional<DepthRange> SharedFrustum(const calib::Camera& ref, const calib::Camera& other);

// The range of z (in `camera`) of the points in front of it that project into its
// image: the [low_quantile, 1 - low_quantile] quantiles of inverse depth, each
// end extended over the points beyond it for as long as consecutive points are
// at most `dense_gap` times the quantiles' span apart (a dense cluster, such as
// the roof of a tall building that covers less than `low_quantile` of the view,
// is scene, while the sparse outliers of a coarse sweep are not), then widened by
// `margin` times the span on both sides, clipped to `limit`. None if fewer than
// `min_points` points are seen.
std::optional<DepthRange> RangeFromPoints(const calib::Camera& camera,
                                          const std::vector<Eigen::Vector3d>& points_in_world,
                                          const DepthRange& limit, double low_quantile = 0.01,
                                          double margin = 0.15, size_t min_points = 20,
                                          double dense_gap = 0.005);

}  // namespace rayspace::depth

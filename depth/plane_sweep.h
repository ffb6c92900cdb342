// Plane-sweep stereo for one reference view against its neighbours (Collins 1996;
// Gallup et al. 2007), any poses.
//
// Hypotheses are fronto-parallel planes z = 1/d of the reference camera, d uniform
// in inverse depth over the range (depth_range.h), the first at 1/far, the last at
// 1/near. For each plane a neighbour's image is warped into the reference by the
// plane's homography
//     H(d) = K_n (R + d t e3^T) K_r^-1,   X_n = R X_r + t  (camera frames),
// and compared over a window W x W with zero-mean normalised cross-correlation:
//     cost = (1 - ZNCC) / 2   in [0, 1]
// (robust to gain and offset between views). A window that leaves the
// neighbour's image (or lies behind it) gives no cost for that neighbour; a
// textureless window (variance below 1e-5 in grey levels of [0, 1]) costs 0.5.
// The per-pixel cost of a plane is the mean of the best ceil(n/2) neighbour
// costs, so that a point occluded in some neighbours still matches in the others
// (Kang et al. 2001); with no neighbour it is 0.5.
// The volume is aggregated semi-globally (semi_global.h), the winner taken per
// pixel, and refined below one hypothesis step by a parabola through the
// aggregated costs of the winner and its two neighbours (in inverse depth).
//
// Parallel over hypotheses with TBB; the result does not depend on the thread
// count.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "depth/depth_range.h"
#include "depth/semi_global.h"
#include "depth/stereo_view.h"

namespace rayspace::depth {

struct SweepOptions {
  int window = 7;        // odd, >= 3
  int hypotheses = 128;  // >= 3
  int best_of = 0;       // neighbour costs averaged per pixel; 0 = ceil(n / 2)
  SemiGlobalOptions semi_global;
};

struct SweepResult {
  // z along the reference optical axis (m); 0 = unknown: the winner lies on the
  // first or last hypothesis (the surface is outside the range) or no neighbour
  // sees the pixel at the winning depth.
  cv::Mat depth;  // CV_32FC1
  cv::Mat cost;   // CV_32FC1, matching cost of the winner in [0, 1] (1 where unknown)
};

SweepResult PlaneSweep(const StereoView& ref, const std::vector<const StereoView*>& neighbours,
                       const DepthRange& range, const SweepOptions& options);

}  // namespace rayspace::depth

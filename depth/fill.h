// Filling the small holes the consistency check leaves in a depth map.
//
// A hole is an 8-connected region of unknown pixels (depth 0). Only holes of at
// most `max_hole_share` of the image's pixels are filled: a larger one is a
// region no neighbour confirms (a surface outside the depth range, a periodic
// texture matched at the wrong depth everywhere), and a depth made up there
// would be a guess.
//
// Each pixel p of a small hole looks along the 8 image directions for the first
// known pixel (at most `max_reach` px away) and takes the weighted median of
// those candidates' depths, with weights
//     w = exp(-|I(p) - I(q)| / grey_sigma) / distance(p, q),
// so the depth comes from the side whose grey level matches (a depth edge in the
// hole follows the image edge) and is always one a surface next to the hole has.
// Where the unconfirmed sweep depth of p lies within `agreement` (relative) of
// that median it is kept instead: it was measured there, just not confirmed.
// A filled pixel's confidence is half the confidence of the candidate chosen
// (filled, not confirmed by any neighbour).
//
// Pixels are filled from the known pixels only (never from other filled ones),
// so the result does not depend on the order or the thread count.
#pragma once

#include <opencv2/core.hpp>

#include "depth/consistency.h"

namespace rayspace::depth {

struct FillOptions {
  double max_hole_share = 0.0025;  // largest hole filled, share of the image's pixels
  int max_reach = 64;              // px searched along each direction
  float grey_sigma = 0.05f;        // grey-level difference (of [0, 1]) that weighs 1/e
  double agreement = 0.02;         // relative agreement of the sweep depth with the fill
  // Only pixels with a known pixel on both sides along at least one of the four
  // axes (horizontal, vertical, the two diagonals; within max_reach) are filled:
  // a hole is closed between its rims, and a surface is never extended past its
  // outline (into the unknown sky beside a roof, around an isolated blob).
  bool between_known = false;
};

// `checked`: the consistent depth and confidence (CV_32FC1, 0 = unknown);
// `sweep`: the unchecked sweep depth of the same view (0 = unknown); `grey`: the
// view's grey levels at the same size. Returns the filled maps; known pixels
// are unchanged.
ConsistentDepth FillSmallHoles(const ConsistentDepth& checked, const cv::Mat& sweep,
                               const cv::Mat& grey, const FillOptions& options = {});

}  // namespace rayspace::depth

// A median filter over the known pixels of a depth map: isolated wrong depths
// (a window matched one stripe period off, a speck of the foreground spilled onto
// the background) take the depth the surface around them has.
//
// For pixel p the known depths (> 0) of the (2r+1) x (2r+1) window centred on p
// are gathered, n of them. If p is known, its depth becomes the lower median of
// those n (p itself among them) and it keeps its confidence. If p is unknown, it
// gets that median only where n is at least `min_known_share` of the window (the
// rim of a hole, not a region no neighbour confirmed; by default never), with half
// the mean confidence of the window's known pixels (filled, not confirmed).
// Pixels outside the image count as unknown.
//
// Reads only the input, so the result does not depend on the order or the
// thread count.
#pragma once

#include "depth/consistency.h"

namespace rayspace::depth {

struct MedianOptions {
  int radius = 4;  // px; the window is (2 radius + 1)^2
  // Share of the window known for an unknown pixel to be filled; 1 (the default)
  // fills none (an unknown pixel is in its own window): filling the rims of the
  // holes raised the demo's transition bands by 0.5 dB more but put wrong depths
  // into occlusion holes (docs/depth.md, step 7).
  double min_known_share = 1.0;
};

// `depth`: CV_32FC1, 0 = unknown; `confidence` of the same size.
ConsistentDepth MedianFilterDepth(const ConsistentDepth& depth, const MedianOptions& options = {});

}  // namespace rayspace::depth

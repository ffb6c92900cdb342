// Semi-global aggregation of a matching-cost volume (Hirschmueller, "Stereo
// Processing by Semiglobal Matching and Mutual Information", PAMI 2008), along 8
// image directions, over depth hypotheses instead of disparities.
//
// For each direction r the path cost is
//   L_r(p, d) = C(p, d) + min(L_r(p-r, d), L_r(p-r, d+-1) + P1,
//                            min_k L_r(p-r, k) + P2(p)) - min_k L_r(p-r, k)
// and the result is S(p, d) = sum_r L_r(p, d). P1 penalises a one-hypothesis step
// (slanted surfaces), P2 a larger jump (depth edges); P2 shrinks where the image
// has an edge between p-r and p (edge-aware: P2(p) = max(P1 + 1, P2 / (1 + |dI| /
// edge_contrast))), so that depth jumps follow intensity edges.
//
// Costs are integers (0 .. 1024 for a matching cost in [0, 1], see
// plane_sweep.h), the volume pixel-major: C[(y * width + x) * count + d].
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace rayspace::depth {

struct SemiGlobalOptions {
  int p1 = 24;                 // cost units (1/1024 of the matching cost range)
  int p2 = 512;                // cost units, >= p1
  float edge_contrast = 0.3f;  // grey-level step at which P2 halves
};

// S for a cost volume of `width` x `height` pixels and `count` hypotheses;
// `grey` (CV_32FC1, same size) drives the edge-aware P2. Requires
// 8 * (1024 + p2) < 65536.
std::vector<uint16_t> AggregateSemiGlobal(const std::vector<uint16_t>& cost, int width, int height,
                                          int count, const cv::Mat& grey,
                                          const SemiGlobalOptions& options);

}  // namespace rayspace::depth

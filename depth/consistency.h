// Multi-view geometric consistency: keep a depth only where the neighbours'
// own depth maps confirm it, and say how many do.
//
// For reference pixel p with depth z the point X = z K^-1 p is projected into each
// neighbour n (pixel q, depth z_n of X in n). The neighbour confirms p if its
// depth map, at the pixel nearest to q, holds D_n(q) with
//     |D_n(q) - z_n| <= tolerance * z_n.
// A depth is kept if at least `min_confirming` neighbours confirm it; its
// confidence is the share of the reference's neighbours that do (1 = all of
// them). Everything else becomes 0 = unknown, confidence 0.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "calib/camera.h"

namespace rayspace::depth {

struct ConsistencyOptions {
  double tolerance = 0.01;  // relative depth difference
  int min_confirming = 1;
};

struct ConsistentDepth {
  cv::Mat depth;       // CV_32FC1, 0 = unknown
  cv::Mat confidence;  // CV_32FC1 in [0, 1]
};

// `cameras[i]` are pinhole cameras of the size of `depths[i]` (CV_32FC1, 0 =
// unknown); `neighbours` lists the views that judge `ref`.
ConsistentDepth CheckConsistency(int ref, const std::vector<calib::Camera>& cameras,
                                 const std::vector<cv::Mat>& depths,
                                 const std::vector<int>& neighbours,
                                 const ConsistencyOptions& options);

}  // namespace rayspace::depth

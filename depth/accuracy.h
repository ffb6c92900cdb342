// Accuracy of estimated depth against true depth (synthetic sequences): the
// numbers the depth bars are stated in.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace rayspace::depth {

struct DepthAccuracy {
  int64_t surface_pixels = 0;        // pixels whose true depth is > 0
  int64_t estimated_pixels = 0;      // of those, pixels with an estimate (> 0)
  double coverage = 0;               // estimated / surface
  double median_relative_error = 0;  // of |estimate - truth| / truth over estimated pixels
  double p90_relative_error = 0;     // 90th percentile of the same
};

// Accumulates pixels of any number of views, then summarises.
class DepthAccuracyMeter {
 public:
  // `estimate` and `truth`: CV_32FC1 of one size, z (m), 0 = unknown / no surface.
  void Add(const cv::Mat& estimate, const cv::Mat& truth);
  DepthAccuracy Summary() const;

 private:
  int64_t surface_pixels_ = 0;
  std::vector<float> relative_errors_;
};

}  // namespace rayspace::depth

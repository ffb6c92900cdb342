#include "depth/accuracy.h"

#include <algorithm>
#include <cmath>

#include "base/error.h"

namespace rayspace::depth {

void DepthAccuracyMeter::Add(const cv::Mat& estimate, const cv::Mat& truth) {
  RAYSPACE_CHECK(estimate.type() == CV_32FC1 && truth.type() == CV_32FC1 &&
                 estimate.size() == truth.size());
  for (int y = 0; y < truth.rows; ++y) {
    const float* e = estimate.ptr<float>(y);
    const float* t = truth.ptr<float>(y);
    for (int x = 0; x < truth.cols; ++x) {
      if (!(t[x] > 0)) continue;
      ++surface_pixels_;
      if (e[x] > 0) relative_errors_.push_back(std::abs(e[x] - t[x]) / t[x]);
    }
  }
}

DepthAccuracy DepthAccuracyMeter::Summary() const {
  DepthAccuracy a;
  a.surface_pixels = surface_pixels_;
  a.estimated_pixels = static_cast<int64_t>(relative_errors_.size());
  a.coverage = surface_pixels_ > 0 ? static_cast<double>(a.estimated_pixels) / surface_pixels_ : 0;
  if (relative_errors_.empty()) return a;
  std::vector<float> sorted = relative_errors_;
  const auto quantile = [&](double q) {
    const size_t i = std::min(sorted.size() - 1, static_cast<size_t>(q * (sorted.size() - 1)));
    std::nth_element(sorted.begin(), sorted.begin() + i, sorted.end());
    return static_cast<double>(sorted[i]);
  };
  a.median_relative_error = quantile(0.5);
  a.p90_relative_error = quantile(0.9);
  return a;
}

}  // namespace rayspace::depth

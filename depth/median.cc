#include "depth/median.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/parallel_for.h>

#include "base/error.h"

namespace rayspace::depth {

ConsistentDepth MedianFilterDepth(const ConsistentDepth& in, const MedianOptions& options) {
  RAYSPACE_CHECK(in.depth.type() == CV_32FC1 && in.confidence.type() == CV_32FC1 &&
                 in.confidence.size() == in.depth.size());
  RAYSPACE_CHECK(options.radius >= 1 && options.min_known_share > 0 && options.min_known_share <= 1,
                 "radius " << options.radius << " share " << options.min_known_share);
  const int width = in.depth.cols, height = in.depth.rows, r = options.radius;
  const int side = 2 * r + 1;
  const int min_known = static_cast<int>(std::ceil(options.min_known_share * side * side));
  ConsistentDepth out{cv::Mat(height, width, CV_32FC1, cv::Scalar(0)),
                      cv::Mat(height, width, CV_32FC1, cv::Scalar(0))};
  tbb::parallel_for(0, height, [&](int y) {
    std::vector<float> known;
    known.reserve(side * side);
    float* out_depth = out.depth.ptr<float>(y);
    float* out_confidence = out.confidence.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      known.clear();
      float confidence_sum = 0;
      for (int v = std::max(0, y - r); v <= std::min(height - 1, y + r); ++v) {
        const float* z = in.depth.ptr<float>(v);
        const float* c = in.confidence.ptr<float>(v);
        for (int u = std::max(0, x - r); u <= std::min(width - 1, x + r); ++u) {
          if (z[u] > 0) {
            known.push_back(z[u]);
            confidence_sum += c[u];
          }
        }
      }
      const int n = static_cast<int>(known.size());
      const bool is_known = in.depth.ptr<float>(y)[x] > 0;
      if (n == 0 || (!is_known && n < min_known)) continue;
      const auto median = known.begin() + (n - 1) / 2;  // the lower median
      std::nth_element(known.begin(), median, known.end());
      out_depth[x] = *median;
      out_confidence[x] =
          is_known ? in.confidence.ptr<float>(y)[x] : 0.5f * confidence_sum / static_cast<float>(n);
    }
  });
  return out;
}

}  // namespace rayspace::depth

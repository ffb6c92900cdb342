#include "depth/fill.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>

#include "base/error.h"

namespace rayspace::depth {

ConsistentDepth FillSmallHoles(const ConsistentDepth& checked, const cv::Mat& sweep,
                               const cv::Mat& grey, const FillOptions& options) {
  const cv::Mat& depth = checked.depth;
  RAYSPACE_CHECK(depth.type() == CV_32FC1 && checked.confidence.type() == CV_32FC1 &&
                 sweep.type() == CV_32FC1 && grey.type() == CV_32FC1);
  RAYSPACE_CHECK(checked.confidence.size() == depth.size() && sweep.size() == depth.size() &&
                 grey.size() == depth.size());
  ConsistentDepth out{depth.clone(), checked.confidence.clone()};
  const cv::Mat unknown = depth <= 0;
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(unknown, labels, stats, centroids, 8, CV_32S);
  const double max_area = options.max_hole_share * static_cast<double>(depth.total());
  std::vector<char> small(count, 0);
  for (int c = 1; c < count; ++c) small[c] = stats.at<int>(c, cv::CC_STAT_AREA) <= max_area;

  static constexpr std::array<std::array<int, 2>, 8> kDirections{
      {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, -1}, {1, -1}, {-1, 1}}};
  const int width = depth.cols, height = depth.rows;
  tbb::parallel_for(0, height, [&](int y) {
    const int* label = labels.ptr<int>(y);
    float* out_depth = out.depth.ptr<float>(y);
    float* out_confidence = out.confidence.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      if (label[x] == 0 || !small[label[x]]) continue;
      struct Candidate {
        float depth, weight, confidence;
      };
      std::array<Candidate, 8> candidates;
      int found = 0;
      unsigned sides = 0;  // bit d: direction d found a known pixel
      const float g = grey.ptr<float>(y)[x];
      for (size_t d = 0; d < kDirections.size(); ++d) {
        const auto& [dx, dy] = kDirections[d];
        const float step = (dx != 0 && dy != 0) ? 1.41421356f : 1.0f;
        for (int r = 1; r <= options.max_reach; ++r) {
          const int u = x + r * dx, v = y + r * dy;
          if (u < 0 || v < 0 || u >= width || v >= height) break;
          const float z = depth.ptr<float>(v)[u];
          if (z <= 0) continue;
          const float difference = std::abs(grey.ptr<float>(v)[u] - g);
          candidates[found++] = {z, std::exp(-difference / options.grey_sigma) / (r * step),
                                 checked.confidence.ptr<float>(v)[u]};
          sides |= 1u << d;
          break;
        }
      }
      if (found == 0) continue;
      // (kDirections lists each axis's two directions in turn: bits 2a, 2a + 1.)
      const bool between = (sides & 0x03u) == 0x03u || (sides & 0x0cu) == 0x0cu ||
                           (sides & 0x30u) == 0x30u || (sides & 0xc0u) == 0xc0u;
      if (options.between_known && !between) continue;
      // Weighted median (ties broken by depth, so the result is unique).
      for (int i = 1; i < found; ++i) {  // insertion sort of <= 8 candidates by depth
        for (int j = i; j > 0 && candidates[j].depth < candidates[j - 1].depth; --j) {
          std::swap(candidates[j], candidates[j - 1]);
        }
      }
      float total = 0;
      for (int i = 0; i < found; ++i) total += candidates[i].weight;
      float running = 0;
      int median = found - 1;
      for (int i = 0; i < found; ++i) {
        running += candidates[i].weight;
        if (running >= 0.5f * total) {
          median = i;
          break;
        }
      }
      const Candidate& chosen = candidates[median];
      const float measured = sweep.ptr<float>(y)[x];
      const bool agrees =
          measured > 0 && std::abs(measured - chosen.depth) <= options.agreement * chosen.depth;
      out_depth[x] = agrees ? measured : chosen.depth;
      out_confidence[x] = 0.5f * chosen.confidence;
    }
  });
  return out;
}

}  // namespace rayspace::depth

#include "depth/semi_global.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/error.h"

namespace rayspace::depth {
namespace {

// One path step for `n` hypotheses; returns min_d of the new path cost. Path
// costs stay below 1024 + P2 + P1 < 32768, so the arithmetic is done in int16
// lanes (the loop vectorises with SSE2).
inline int PathStep(const uint16_t* cost_u, const uint16_t* prev_u, int prev_min, int p1, int p2,
                    int n, uint16_t* out_u) {
  const auto* cost = reinterpret_cast<const int16_t*>(cost_u);
  const auto* prev = reinterpret_cast<const int16_t*>(prev_u);
  auto* out = reinterpret_cast<int16_t*>(out_u);
  const int16_t jump = static_cast<int16_t>(prev_min + p2);
  const int16_t penalty = static_cast<int16_t>(p1);
  const int16_t base = static_cast<int16_t>(prev_min);
  if (n == 1) {
    out[0] = static_cast<int16_t>(cost[0] + std::min(prev[0], jump) - base);
    return out[0];
  }
  int16_t best = std::numeric_limits<int16_t>::max();
  {
    const int16_t v = std::min({prev[0], static_cast<int16_t>(prev[1] + penalty), jump});
    out[0] = static_cast<int16_t>(cost[0] + v - base);
    best = std::min(best, out[0]);
  }
  for (int d = 1; d < n - 1; ++d) {
    const int16_t side = static_cast<int16_t>(std::min(prev[d - 1], prev[d + 1]) + penalty);
    const int16_t v = std::min(std::min(prev[d], side), jump);
    const int16_t l = static_cast<int16_t>(cost[d] + v - base);
    out[d] = l;
    best = std::min(best, l);
  }
  {
    const int16_t v = std::min({prev[n - 1], static_cast<int16_t>(prev[n - 2] + penalty), jump});
    out[n - 1] = static_cast<int16_t>(cost[n - 1] + v - base);
    best = std::min(best, out[n - 1]);
  }
  return best;
}

inline int StartPath(const uint16_t* cost, int n, uint16_t* out) {
  int best = 1 << 30;
  for (int d = 0; d < n; ++d) {
    out[d] = cost[d];
    best = std::min<int>(best, cost[d]);
  }
  return best;
}

struct Pass {
  int step;  // +1: top-left to bottom-right; -1: the reverse
};

// One sweep over the image handling four directions: along the row (from the
// previous pixel) and from the previous row (straight, and both diagonals).
void Sweep(const std::vector<uint16_t>& cost, int width, int height, int n, const cv::Mat& grey,
           const SemiGlobalOptions& options, int step, std::vector<uint16_t>& total) {
  const size_t row_size = static_cast<size_t>(width) * n;
  // Previous and current row path costs for the 3 row-to-row directions.
  std::vector<uint16_t> prev(3 * row_size), curr(3 * row_size);
  std::vector<int> prev_min(3 * width), curr_min(3 * width);
  std::vector<uint16_t> along(n), along_next(n);
  const auto p2_for = [&](float a, float b) {
    const float contrast = std::abs(a - b) / options.edge_contrast;
    return std::max(options.p1 + 1, static_cast<int>(options.p2 / (1.0f + contrast)));
  };
  const int y_begin = step > 0 ? 0 : height - 1, y_end = step > 0 ? height : -1;
  const int x_begin = step > 0 ? 0 : width - 1, x_end = step > 0 ? width : -1;
  for (int y = y_begin; y != y_end; y += step) {
    const bool has_prev_row = y != y_begin;
    const float* g = grey.ptr<float>(y);
    const float* g_prev = has_prev_row ? grey.ptr<float>(y - step) : nullptr;
    int along_min = 0;
    for (int x = x_begin; x != x_end; x += step) {
      const size_t p = static_cast<size_t>(y) * width + x;
      const uint16_t* c = cost.data() + p * n;
      uint16_t* s = total.data() + p * n;
      // Along the row.
      if (x == x_begin) {
        along_min = StartPath(c, n, along.data());
      } else {
        along_min = PathStep(c, along.data(), along_min, options.p1, p2_for(g[x], g[x - step]), n,
                             along_next.data());
        along.swap(along_next);
      }
      for (int d = 0; d < n; ++d) s[d] = static_cast<uint16_t>(s[d] + along[d]);
      // From the previous row: straight (k = 0) and the two diagonals (k = 1, 2).
      for (int k = 0; k < 3; ++k) {
        const int dx = k == 0 ? 0 : (k == 1 ? -step : step);
        const int xp = x + dx;
        uint16_t* out = curr.data() + k * row_size + static_cast<size_t>(x) * n;
        int best;
        if (!has_prev_row || xp < 0 || xp >= width) {
          best = StartPath(c, n, out);
        } else {
          best = PathStep(c, prev.data() + k * row_size + static_cast<size_t>(xp) * n,
                          prev_min[k * width + xp], options.p1, p2_for(g[x], g_prev[xp]), n, out);
        }
        curr_min[k * width + x] = best;
        for (int d = 0; d < n; ++d) s[d] = static_cast<uint16_t>(s[d] + out[d]);
      }
    }
    prev.swap(curr);
    prev_min.swap(curr_min);
  }
}

}  // namespace

std::vector<uint16_t> AggregateSemiGlobal(const std::vector<uint16_t>& cost, int width, int height,
                                          int count, const cv::Mat& grey,
                                          const SemiGlobalOptions& options) {
  RAYSPACE_CHECK(width > 0 && height > 0 && count > 0);
  RAYSPACE_CHECK(cost.size() == static_cast<size_t>(width) * height * count);
  RAYSPACE_CHECK(grey.type() == CV_32FC1 && grey.cols == width && grey.rows == height);
  RAYSPACE_CHECK(options.p1 >= 0 && options.p2 >= options.p1 && 8 * (1024 + options.p2) < 65536,
                 "P1 " << options.p1 << " P2 " << options.p2);
  std::vector<uint16_t> total(cost.size(), 0);
  Sweep(cost, width, height, count, grey, options, +1, total);
  Sweep(cost, width, height, count, grey, options, -1, total);
  return total;
}

}  // namespace rayspace::depth

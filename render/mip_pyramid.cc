#include "render/mip_pyramid.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "base/error.h"

namespace rayspace::render {

double LargerSingularValue(const Eigen::Matrix2d& jacobian) {
  // J^T J = [[p, q], [q, r]]: eigenvalues (p + r) / 2 +- sqrt(((p - r) / 2)^2 + q^2).
  const Eigen::Matrix2d m = jacobian.transpose() * jacobian;
  const double half_sum = 0.5 * (m(0, 0) + m(1, 1));
  const double half_difference = 0.5 * (m(0, 0) - m(1, 1));
  return std::sqrt(half_sum + std::hypot(half_difference, m(0, 1)));
}

MipPyramid::MipPyramid(const uint8_t* rgb, int width, int height) : base_{rgb, width, height} {
  RAYSPACE_CHECK(width > 0 && height > 0,
                 "mip pyramid of a " << width << "x" << height << " image");
  for (int w = width, h = height; w > 1 || h > 1; w = (w + 1) / 2, h = (h + 1) / 2) {
    ++level_count_;
  }
}

MipLevel MipPyramid::Level(int level) const {
  level = std::clamp(level, 0, level_count_ - 1);
  if (level == 0) return base_;
  std::call_once(built_, [this] {
    // Each level from the previous: the rounded mean of its 2x2 pixels, the
    // last column and row repeated where the previous size is odd (the border
    // rule of SampleRgb8's kernels).
    pixels_.resize(level_count_ - 1);
    std::vector<MipLevel> levels(level_count_);
    levels[0] = base_;
    for (int l = 1; l < level_count_; ++l) {
      const MipLevel& from = levels[l - 1];
      const int w = (from.width + 1) / 2, h = (from.height + 1) / 2;
      std::vector<uint8_t>& to = pixels_[l - 1];
      to.resize(static_cast<size_t>(w) * h * 3);
      const size_t from_row = static_cast<size_t>(from.width) * 3;
      for (int y = 0; y < h; ++y) {
        const uint8_t* top = from.rgb + static_cast<size_t>(2 * y) * from_row;
        const uint8_t* bottom = 2 * y + 1 < from.height ? top + from_row : top;
        uint8_t* out = to.data() + static_cast<size_t>(y) * w * 3;
        for (int x = 0; x < w; ++x) {
          const size_t left = static_cast<size_t>(2 * x) * 3;
          const size_t right = 2 * x + 1 < from.width ? left + 3 : left;
          for (int c = 0; c < 3; ++c) {
            const int sum = top[left + c] + top[right + c] + bottom[left + c] + bottom[right + c];
            out[3 * x + c] = static_cast<uint8_t>((sum + 2) >> 2);
          }
        }
      }
      levels[l] = {to.data(), w, h};
    }
    levels_ = std::move(levels);
  });
  return levels_[level];
}

MipBlend BlendFor(const MipPyramid& pyramid, double level) {
  const int last = pyramid.LevelCount() - 1;
  const int fine = std::clamp(static_cast<int>(std::floor(level)), 0, last);
  MipBlend blend;
  blend.fine = pyramid.Level(fine);
  blend.fine_scale = std::ldexp(1.0, -fine);
  if (fine < last) {
    blend.coarse = pyramid.Level(fine + 1);
    blend.coarse_scale = std::ldexp(1.0, -(fine + 1));
    blend.coarse_weight = static_cast<float>(std::clamp(level - fine, 0.0, 1.0));
  }
  return blend;
}

}  // namespace rayspace::render

// MipPyramid: a source image's minification levels (Williams 1983, "Pyramidal
// parametrics"), for output samples whose footprint in the source spans more than
// one source pixel (zoomed-out fragments, oblique views, the depth-varying scale
// of multiperspective images), where the kernels of render/source_image.h alone
// alias.
//
// Level 0 is the image; level L + 1 is level L box-filtered 2x2 (the four pixels'
// rounded mean, border pixels repeated where a size is odd), down to 1x1. Level L
// pixel (x, y) covers level-0 pixels [2^L x, 2^L (x + 1)) x [2^L y, 2^L (y + 1)),
// so level-0 position p (centre of the top-left pixel at 0) is level-L position
// (p + 0.5) / 2^L - 0.5.
//
// A sample of footprint f source pixels reads level L = log2 f: the image's
// kernel on levels floor(L) and floor(L) + 1 at the sample's position, blended
// linearly by L - floor(L) (trilinear for bilinear). Footprints f <= 1 read level
// 0 through SampleRgb8 itself: the same bits as without a pyramid.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

#include <Eigen/Core>

#include "render/source_image.h"
#include "scene/interpolation.h"

namespace rayspace::render {

// One level: 8-bit RGB, row-major, 3 * width bytes per row (SampleRgb8's layout).
struct MipLevel {
  const uint8_t* rgb = nullptr;
  int width = 0, height = 0;
};

// The larger singular value of a 2x2 Jacobian (source pixels per output pixel):
// the longest semi-axis of the ellipse a unit circle of output maps to, sqrt of
// the larger eigenvalue of J^T J.
double LargerSingularValue(const Eigen::Matrix2d& jacobian);

// The level for a footprint of `footprint_px` source pixels: log2 of it where it
// exceeds 1, else 0 (also for NaN). Within kMipLevelSnap of a whole level it is
// that level: a footprint of 1 or 4 that the maps' rounding made 1 + 1e-15 or
// 4 (1 + 1e-15) reads level 0 alone (the bits of "none") or level 2 alone, not
// a blend with a weight of 1e-15 at twice the cost.
inline constexpr double kMipLevelSnap = 1e-9;
inline double MipLevelFor(double footprint_px) {
  if (!(footprint_px > 1)) return 0.0;
  const double level = std::log2(footprint_px);
  const double whole = std::round(level);
  return std::abs(level - whole) < kMipLevelSnap ? whole : level;
}

class MipPyramid {
 public:
  // Over level 0 `rgb` (not copied: it must outlive the pyramid). Builds nothing.
  MipPyramid(const uint8_t* rgb, int width, int height);
  MipPyramid(const MipPyramid&) = delete;
  MipPyramid& operator=(const MipPyramid&) = delete;

  // Levels 0 .. LevelCount() - 1 (the last is 1x1).
  int LevelCount() const { return level_count_; }

  // Level `level` (clamped to [0, LevelCount() - 1]). Thread-safe: the first call
  // for a level >= 1 builds every level once; level 0 builds nothing.
  // Levels 1 and up take at most a third of level 0's bytes.
  MipLevel Level(int level) const;

 private:
  MipLevel base_;
  int level_count_ = 1;
  mutable std::once_flag built_;
  mutable std::vector<std::vector<uint8_t>> pixels_;  // levels 1 ..
  mutable std::vector<MipLevel> levels_;              // 0 .. LevelCount() - 1, once built
};

// The two levels a sample of level `level` > 0 reads and their blend (see the
// file comment), chosen once per run of samples of one footprint.
struct MipBlend {
  MipLevel fine, coarse;
  double fine_scale = 1, coarse_scale = 0.5;  // 2^-floor(L), 2^-(floor(L) + 1)
  float coarse_weight = 0;                    // L - floor(L); 0 at the last level
};
MipBlend BlendFor(const MipPyramid& pyramid, double level);

// acc[c] += weight * (the colour `kernel` gives through the pyramid at level-0
// position (x, y))[c], c = 0, 1, 2 (see the file comment): AddSampleRgb8 on the
// finer level with weight (1 - f) weight and on the coarser with f weight
// (f = coarse_weight; the coarser is not read where f = 0). Positions are clamped
// to each level as SampleRgb8 does; acc[3] is scratch.
inline void AddSampleMip(scene::Interpolation kernel, const MipBlend& blend, double x, double y,
                         float weight, float* acc) {
  const double fx = blend.fine_scale == 1 ? x : (x + 0.5) * blend.fine_scale - 0.5;
  const double fy = blend.fine_scale == 1 ? y : (y + 0.5) * blend.fine_scale - 0.5;
  const float f = blend.coarse_weight;
  AddSampleRgb8(kernel, blend.fine.rgb, blend.fine.width, blend.fine.height, fx, fy,
                weight * (1 - f), acc);
  if (f == 0) return;
  AddSampleRgb8(kernel, blend.coarse.rgb, blend.coarse.width, blend.coarse.height,
                (x + 0.5) * blend.coarse_scale - 0.5, (y + 0.5) * blend.coarse_scale - 0.5,
                weight * f, acc);
}

// AddSampleMip's colour (weight 1, from 0).
inline Eigen::Vector3f SampleMip(scene::Interpolation kernel, const MipBlend& blend, double x,
                                 double y) {
  alignas(16) float acc[4] = {0, 0, 0, 0};
  AddSampleMip(kernel, blend, x, y, 1.0f, acc);
  return {acc[0], acc[1], acc[2]};
}

}  // namespace rayspace::render

// ViewSampler: bilinear samples of one source view's image at pixel positions.
//
// The tiler's copy path uses it for triangles whose three vertices come from one
// reference image (paper section 4.3: such a triangle "can be directly copied from
// the image fragment"): it warps source pixels instead of resampling rays.
// lightfield::LightField implements it over a calibrated sequence; the tiler
// knows only this interface.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>

#include <Eigen/Core>

#include "scene/radiance.h"

namespace rayspace::render {

// Bilinear colour of an 8-bit RGB image (row-major, 3 bytes per pixel, rows of
// 3 * width bytes) at pixel (x, y), centre of the top-left pixel at (0,0),
// clamped to the border pixels; channels in [0, 1]. The one formula behind
// LightField::SampleView, LightField::Sample and the tiler's copy path.
inline Eigen::Vector3f BilinearRgb8(const uint8_t* rgb, int width, int height, double x, double y) {
  x = std::clamp(x, 0.0, static_cast<double>(width - 1));
  y = std::clamp(y, 0.0, static_cast<double>(height - 1));
  const int x0 = std::min(static_cast<int>(x), width - 2 < 0 ? 0 : width - 2);
  const int y0 = std::min(static_cast<int>(y), height - 2 < 0 ? 0 : height - 2);
  const int x1 = std::min(x0 + 1, width - 1), y1 = std::min(y0 + 1, height - 1);
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const uint8_t* p00 = rgb + (static_cast<size_t>(y0) * width + x0) * 3;
  const uint8_t* p10 = rgb + (static_cast<size_t>(y0) * width + x1) * 3;
  const uint8_t* p01 = rgb + (static_cast<size_t>(y1) * width + x0) * 3;
  const uint8_t* p11 = rgb + (static_cast<size_t>(y1) * width + x1) * 3;
  const float w00 = (1 - ax) * (1 - ay), w10 = ax * (1 - ay), w01 = (1 - ax) * ay, w11 = ax * ay;
  constexpr float kScale = 1.0f / 255.0f;
  Eigen::Vector3f c;
  for (int ch = 0; ch < 3; ++ch) {
    c[ch] = (w00 * p00[ch] + w10 * p10[ch] + w01 * p01[ch] + w11 * p11[ch]) * kScale;
  }
  return c;
}

// One view's decoded 8-bit RGB image, held in memory (pinned in the
// sampler's memory) while this object lives. Read with BilinearRgb8.
struct PinnedViewImage {
  std::shared_ptr<const void> hold;
  const uint8_t* rgb = nullptr;  // row-major, 3 bytes per pixel, 3 * width per row
  int width = 0, height = 0;
};

class ViewSampler {
 public:
  virtual ~ViewSampler() = default;
  // Thread-safe. `pixels` are in the view's pixel coordinates (centre of the
  // top-left pixel at (0,0)); outside the image gives alpha 0.
  virtual void SampleView(size_t view_index, std::span<const Eigen::Vector2d> pixels,
                          std::span<scene::RaySample> out) const = 0;

  // The fast form of SampleView for callers that sample many pixels of one view
  // (the tiler's copy path): the view's 8-bit RGB image held in memory while the
  // result lives, such that SampleView(view, {p}) equals BilinearRgb8 at p
  // (alpha 1) inside [-0.5, size - 0.5] and alpha 0 outside. None if the sampler
  // has no such image (the caller then uses SampleView).
  virtual std::optional<PinnedViewImage> PinViewImage(size_t /*view_index*/) const {
    return std::nullopt;
  }
};

}  // namespace rayspace::render

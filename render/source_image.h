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

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

#if defined(__SSE2__)
// BilinearRgb8's arithmetic where its four taps are inside the image without
// clamping: p00 = (x0, y0), p10 = p00 + 3, p01 = p00 + row_bytes, p11 = p01 + 3,
// read as two 8-byte loads (bytes p00..p00+7 and p01..p01+7 must be inside the
// image), weights w00..w11 broadcast or per lane. Lanes (r, g, b, x): the same
// products and sums in the same order as BilinearRgb8, so the same bits; lane 3
// mixes the next pixel's red and is the caller's to ignore.
inline __m128 InteriorBilinearSse2(const uint8_t* p00, size_t row_bytes, __m128 w00, __m128 w10,
                                   __m128 w01, __m128 w11) {
  const __m128i zero = _mm_setzero_si128();
  const __m128i top =
      _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p00)), zero);
  const __m128i bottom =
      _mm_unpacklo_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p00 + row_bytes)), zero);
  const __m128 t00 = _mm_cvtepi32_ps(_mm_unpacklo_epi16(top, zero));
  const __m128 t10 = _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_srli_si128(top, 6), zero));
  const __m128 t01 = _mm_cvtepi32_ps(_mm_unpacklo_epi16(bottom, zero));
  const __m128 t11 = _mm_cvtepi32_ps(_mm_unpacklo_epi16(_mm_srli_si128(bottom, 6), zero));
  __m128 sum = _mm_mul_ps(w00, t00);
  sum = _mm_add_ps(sum, _mm_mul_ps(w10, t10));
  sum = _mm_add_ps(sum, _mm_mul_ps(w01, t01));
  sum = _mm_add_ps(sum, _mm_mul_ps(w11, t11));
  return _mm_mul_ps(sum, _mm_set1_ps(1.0f / 255.0f));
}
#endif

// acc[c] += weight * BilinearRgb8(...)[c] for c = 0, 1, 2, the same bits (float
// products and sums in the same order); acc[3] is scratch. Where the four taps
// are inside the image (nothing to clamp) the three channels are done at once
// in SSE2 lanes, reading 8 bytes per tap row.
inline void AddBilinearRgb8(const uint8_t* rgb, int width, int height, double x, double y,
                            float weight, float* acc) {
#if defined(__SSE2__)
  if (x >= 0 && y >= 0 && x < width - 1 && y < height - 1) {
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const size_t row_bytes = static_cast<size_t>(width) * 3;
    const size_t offset = static_cast<size_t>(y0) * row_bytes + static_cast<size_t>(x0) * 3;
    if (offset + row_bytes + 8 <= row_bytes * static_cast<size_t>(height)) {
      const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
      const float w00 = (1 - ax) * (1 - ay), w10 = ax * (1 - ay), w01 = (1 - ax) * ay,
                  w11 = ax * ay;
      const __m128 sum = InteriorBilinearSse2(rgb + offset, row_bytes, _mm_set1_ps(w00),
                                              _mm_set1_ps(w10), _mm_set1_ps(w01), _mm_set1_ps(w11));
      _mm_storeu_ps(acc, _mm_add_ps(_mm_loadu_ps(acc), _mm_mul_ps(_mm_set1_ps(weight), sum)));
      return;
    }
  }
#endif
  const Eigen::Vector3f value = BilinearRgb8(rgb, width, height, x, y);
  for (int c = 0; c < 3; ++c) acc[c] += weight * value[c];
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

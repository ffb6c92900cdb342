// ViewSampler: samples of one source view's image at pixel positions (bilinear,
// bicubic or Lanczos-3: scene::Interpolation).
//
// The tiler's copy path uses it for triangles whose three vertices come from one
// reference image (paper section 4.3: such a triangle "can be directly copied from
// the image fragment"): it warps source pixels instead of resampling rays.
// lightfield::LightField implements it over a calibrated sequence; the tiler
// knows only this interface.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <numbers>
#include <optional>
#include <span>

#include <Eigen/Core>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "scene/interpolation.h"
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

// Bicubic colour of an 8-bit RGB image at pixel (x, y), the same conventions as
// BilinearRgb8: Keys cubic convolution with a = -0.5 (Keys 1981: the choice that
// reproduces polynomials up to degree 2), separable, 4x4 taps around (x, y). The
// position is clamped to [0, size - 1] and the taps to the border pixels (as
// BilinearRgb8 does); channels clamped to [0, 1] (the kernel rings at edges).
// Weights and sums in double, rows first.
inline Eigen::Vector3f BicubicRgb8(const uint8_t* rgb, int width, int height, double x, double y);

// Lanczos-3 colour: the same conventions with the windowed sinc
// L(d) = sinc(d) sinc(d / 3) for |d| < 3 (sinc(d) = sin(pi d) / (pi d)), 6x6
// taps, each axis's weights normalised to sum 1. Not exactly linear: a ramp is
// reproduced to within 0.02 px of its position (the normalised weights' first
// moment), where bicubic is exact.
inline Eigen::Vector3f Lanczos3Rgb8(const uint8_t* rgb, int width, int height, double x, double y);

namespace source_image_internal {
// Keys cubic convolution weights, a = -0.5, for the taps x0 - 1 .. x0 + 2 of a
// position x0 + t, t in [0, 1): k(1 + t), k(t), k(1 - t), k(2 - t) with
// k(s) = 1.5 |s|^3 - 2.5 |s|^2 + 1 (|s| <= 1), -0.5 |s|^3 + 2.5 |s|^2 - 4 |s| + 2
// (1 < |s| < 2).
inline std::array<double, 4> CubicWeights(double t) {
  const double u = 1 - t;
  return {((-0.5 * t + 1) * t - 0.5) * t,   // k(1 + t) = -0.5 t^3 + t^2 - 0.5 t
          (1.5 * t - 2.5) * t * t + 1,      // k(t)
          (1.5 * u - 2.5) * u * u + 1,      // k(1 - t)
          ((-0.5 * u + 1) * u - 0.5) * u};  // k(2 - t) = k(1 + u), u = 1 - t
}

// Lanczos-3 weights for the taps x0 - 2 .. x0 + 3 of x0 + t, t in [0, 1):
// L(t - k), k = -2..3, normalised to sum 1. sin(pi (t - k)) = (-1)^k sin(pi t),
// and sin(pi (t - k) / 3) by the angle difference from sin and cos of pi t / 3, so
// three trigonometric calls per axis; t = 0 gives the single tap x0 exactly.
inline std::array<double, 6> Lanczos3Weights(double t) {
  std::array<double, 6> w{};
  if (t == 0) {
    w[2] = 1;
    return w;
  }
  constexpr double kPi = std::numbers::pi;
  const double s = std::sin(kPi * t);
  const double s3 = std::sin(kPi * t / 3), c3 = std::cos(kPi * t / 3);
  // sin(k pi / 3) and cos(k pi / 3) for k = -2..3.
  constexpr double kHalfRoot3 = 0.86602540378443864676;
  constexpr std::array<double, 6> kSin = {-kHalfRoot3, -kHalfRoot3, 0, kHalfRoot3, kHalfRoot3, 0};
  constexpr std::array<double, 6> kCos = {-0.5, 0.5, 1, 0.5, -0.5, -1};
  double sum = 0;
  for (int i = 0; i < 6; ++i) {
    const int k = i - 2;
    const double d = t - k;
    const double sin_d = (k % 2 == 0) ? s : -s;         // sin(pi d)
    const double sin_d3 = s3 * kCos[i] - c3 * kSin[i];  // sin(pi d / 3)
    w[i] = 3 * sin_d * sin_d3 / (kPi * kPi * d * d);
    sum += w[i];
  }
  for (double& weight : w) weight /= sum;
  return w;
}

// The separable sum over N x N taps starting at (x0 - kBefore, y0 - kBefore)
// (kBefore = N / 2 - 1), clamped to the border pixels, with weights wx and wy:
// rows first (sum over j of wx[j] p, from 0), then the column of row sums, in
// double; the colour clamped to [0, 1]. With SSE2 the three channels of a tap
// are converted and accumulated at once (two lanes for r and g, one for b): the
// same double products and sums per channel in the same order, so the same bits.
template <size_t N>
struct SeparableTaps {
  static constexpr int kBefore = static_cast<int>(N) / 2 - 1;
  std::array<size_t, N> columns;  // byte offsets in a row, clamped to the border pixels
  size_t row_bytes;
  // Whether every tap's 4-byte read (its pixel and the next byte) is inside the
  // image: not at the image's last pixel.
  bool wide_reads;

  SeparableTaps(int width, int height, int x0, int y0) {
    for (size_t j = 0; j < N; ++j) {
      columns[j] =
          static_cast<size_t>(std::clamp(x0 - kBefore + static_cast<int>(j), 0, width - 1)) * 3;
    }
    row_bytes = static_cast<size_t>(width) * 3;
    const int last_row = std::clamp(y0 - kBefore + static_cast<int>(N) - 1, 0, height - 1);
    wide_reads = last_row < height - 1 || columns[N - 1] < row_bytes - 3;
  }
  // Tap row i's first byte, clamped to the border rows.
  const uint8_t* Row(const uint8_t* rgb, int height, int y0, size_t i) const {
    return rgb +
           static_cast<size_t>(std::clamp(y0 - kBefore + static_cast<int>(i), 0, height - 1)) *
               row_bytes;
  }
};

// The separable sums' colour: sum / 255 clamped to [0, 1], as float.
inline Eigen::Vector3f SeparableColour(const double* sum) {
  Eigen::Vector3f c;
  for (int ch = 0; ch < 3; ++ch) {
    c[ch] = static_cast<float>(std::clamp(sum[ch] * (1.0 / 255.0), 0.0, 1.0));
  }
  return c;
}

template <size_t N>
Eigen::Vector3f SeparableSum(const uint8_t* rgb, int width, int height, int x0, int y0,
                             const std::array<double, N>& wx, const std::array<double, N>& wy) {
  const SeparableTaps<N> taps(width, height, x0, y0);
  double sum[3] = {0, 0, 0};
#if defined(__SSE2__)
  if (taps.wide_reads) {
    const __m128i zero = _mm_setzero_si128();
    __m128d sum_rg = _mm_setzero_pd(), sum_b = _mm_setzero_pd();
    for (size_t i = 0; i < N; ++i) {
      const uint8_t* p = taps.Row(rgb, height, y0, i);
      __m128d row_rg = _mm_setzero_pd(), row_b = _mm_setzero_pd();
      for (size_t j = 0; j < N; ++j) {
        int32_t bytes;
        std::memcpy(&bytes, p + taps.columns[j], 4);
        const __m128i tap =
            _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128(bytes), zero), zero);
        const __m128d w = _mm_set1_pd(wx[j]);
        row_rg = _mm_add_pd(row_rg, _mm_mul_pd(w, _mm_cvtepi32_pd(tap)));
        row_b = _mm_add_pd(row_b, _mm_mul_pd(w, _mm_cvtepi32_pd(_mm_srli_si128(tap, 8))));
      }
      const __m128d w = _mm_set1_pd(wy[i]);
      sum_rg = _mm_add_pd(sum_rg, _mm_mul_pd(w, row_rg));
      sum_b = _mm_add_pd(sum_b, _mm_mul_pd(w, row_b));
    }
    _mm_storeu_pd(sum, sum_rg);
    sum[2] = _mm_cvtsd_f64(sum_b);
    return SeparableColour(sum);
  }
#endif
  for (size_t i = 0; i < N; ++i) {
    const uint8_t* p = taps.Row(rgb, height, y0, i);
    double row_sum[3] = {0, 0, 0};
    for (size_t j = 0; j < N; ++j) {
      for (int ch = 0; ch < 3; ++ch) row_sum[ch] += wx[j] * p[taps.columns[j] + ch];
    }
    for (int ch = 0; ch < 3; ++ch) sum[ch] += wy[i] * row_sum[ch];
  }
  return SeparableColour(sum);
}

// The position clamped to [0, size - 1], its taps' first pixel and weights, and
// SeparableSum.
template <size_t N>
Eigen::Vector3f Separable(const uint8_t* rgb, int width, int height, double x, double y,
                          std::array<double, N> (*weights)(double)) {
  x = std::clamp(x, 0.0, static_cast<double>(width - 1));
  y = std::clamp(y, 0.0, static_cast<double>(height - 1));
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);  // floor: x, y >= 0
  return SeparableSum<N>(rgb, width, height, x0, y0, weights(x - x0), weights(y - y0));
}
}  // namespace source_image_internal

inline Eigen::Vector3f BicubicRgb8(const uint8_t* rgb, int width, int height, double x, double y) {
  return source_image_internal::Separable<4>(rgb, width, height, x, y,
                                             &source_image_internal::CubicWeights);
}

inline Eigen::Vector3f Lanczos3Rgb8(const uint8_t* rgb, int width, int height, double x, double y) {
  return source_image_internal::Separable<6>(rgb, width, height, x, y,
                                             &source_image_internal::Lanczos3Weights);
}

// The colour `kernel` gives at (x, y): BilinearRgb8, BicubicRgb8 or Lanczos3Rgb8.
inline Eigen::Vector3f SampleRgb8(scene::Interpolation kernel, const uint8_t* rgb, int width,
                                  int height, double x, double y) {
  switch (kernel) {
    case scene::Interpolation::kBicubic:
      return BicubicRgb8(rgb, width, height, x, y);
    case scene::Interpolation::kLanczos3:
      return Lanczos3Rgb8(rgb, width, height, x, y);
    case scene::Interpolation::kBilinear:
      break;
  }
  return BilinearRgb8(rgb, width, height, x, y);
}

// acc[c] += weight * SampleRgb8(kernel, ...)[c] for c = 0, 1, 2, the same bits
// (AddBilinearRgb8 for bilinear); acc[3] is scratch.
inline void AddSampleRgb8(scene::Interpolation kernel, const uint8_t* rgb, int width, int height,
                          double x, double y, float weight, float* acc) {
  if (kernel == scene::Interpolation::kBilinear) {
    AddBilinearRgb8(rgb, width, height, x, y, weight, acc);
    return;
  }
  const Eigen::Vector3f value = SampleRgb8(kernel, rgb, width, height, x, y);
  for (int c = 0; c < 3; ++c) acc[c] += weight * value[c];
}

class MipPyramid;  // render/mip_pyramid.h

// One view's decoded 8-bit RGB image, held in memory (pinned in the
// sampler's memory) while this object lives. Read with SampleRgb8(kernel, ...).
struct PinnedViewImage {
  std::shared_ptr<const void> hold;
  const uint8_t* rgb = nullptr;  // row-major, 3 bytes per pixel, 3 * width per row
  int width = 0, height = 0;
  // The kernel the sampler's own lookups (SampleView) use on this image.
  scene::Interpolation kernel = scene::Interpolation::kBilinear;
  // Minification: the image's mip levels (held by `hold`; level 0 is `rgb`), read
  // where a sample's footprint exceeds one pixel; null: the kernel on `rgb` alone
  // whatever the footprint (scene::Minification::kNone).
  const MipPyramid* pyramid = nullptr;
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
  // result lives, such that SampleView(view, {p}) equals SampleRgb8(kernel, ...)
  // at p (alpha 1) inside [-0.5, size - 0.5] and alpha 0 outside. None if the sampler
  // has no such image (the caller then uses SampleView).
  virtual std::optional<PinnedViewImage> PinViewImage(size_t /*view_index*/) const {
    return std::nullopt;
  }
};

}  // namespace rayspace::render

#include "render/copy_path.h"

#include <algorithm>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace rayspace::render {

int64_t CountCopyTriangles(const mosaic::RayMesh& mesh) {
  int64_t count = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    if (mesh.vertices[tri[0]].covered && mesh.vertices[tri[1]].covered &&
        mesh.vertices[tri[2]].covered && mosaic::CopyFragment(mesh, static_cast<int>(t)) >= 0) {
      ++count;
    }
  }
  return count;
}

const PinnedViewImage* PinnedFragments::Get(const mosaic::RayMesh& mesh, const ViewSampler& sampler,
                                            int fragment) {
  const std::optional<PinnedViewImage>* pinned = nullptr;
  for (const auto& [f, held] : images_) {
    if (f == fragment) pinned = &held;
  }
  if (pinned == nullptr) {
    images_.emplace_back(fragment, sampler.PinViewImage(mesh.fragments[fragment].view_index));
    pinned = &images_.back().second;
  }
  return pinned->has_value() ? &**pinned : nullptr;
}

#if !defined(__SSE2__)
namespace {

constexpr float kScale = 1.0f / 255.0f;

// BilinearRgb8's arithmetic for a position whose four taps are inside the image
// without clamping: ax = (float) (sx - x0), ay = (float) (sy - y0) and the taps
// p00 = (x0, y0), p10 = p00 + 3, p01 = p00 + row_bytes, p11 = p01 + 3. The same
// float operations in the same order per channel, so the same bits.
inline void InteriorBilinearScalar(const uint8_t* p00, size_t row_bytes, float ax, float ay,
                                   float* out) {
  const float w00 = (1 - ax) * (1 - ay), w10 = ax * (1 - ay), w01 = (1 - ax) * ay, w11 = ax * ay;
  const uint8_t* p01 = p00 + row_bytes;
  for (int ch = 0; ch < 3; ++ch) {
    out[ch] = (w00 * p00[ch] + w10 * p00[3 + ch] + w01 * p01[ch] + w11 * p01[3 + ch]) * kScale;
  }
  out[3] = 1.0f;
}

}  // namespace
#endif

void CopyRow(const PinnedViewImage& image, const Eigen::Matrix<double, 2, 3>& source, double y,
             int x_begin, int x_end, const cv::Vec4f& outside, cv::Vec4f* out) {
  // The source pixel is affine in x along the row: sx = a x + bx, sy = c x + by.
  const double a = source(0, 0), c = source(1, 0);
  const double bx = source(0, 1) * y + source(0, 2), by = source(1, 1) * y + source(1, 2);
  const double x_max = image.width - 0.5, y_max = image.height - 0.5;
  // Interior: 0 <= sx < width - 1 and 0 <= sy < height - 1 (BilinearRgb8 clamps
  // nothing there), and the taps' 8-byte reads (two pixels and two bytes past
  // them) inside the image.
  const double x_inner = image.width - 1, y_inner = image.height - 1;
  const size_t row_bytes = static_cast<size_t>(image.width) * 3;
  const size_t total_bytes = row_bytes * static_cast<size_t>(image.height);
  const size_t last_read = total_bytes >= row_bytes + 8 ? total_bytes - row_bytes - 8 : 0;
  const uint8_t* rgb = image.rgb;
  int x = x_begin;
  auto border = [&](double sx, double sy) {
    if (!(sx >= -0.5 && sy >= -0.5 && sx <= x_max && sy <= y_max)) {
      *out = outside;
      return;
    }
    const Eigen::Vector3f value = SampleRgb8(image.kernel, rgb, image.width, image.height, sx, sy);
    *out = cv::Vec4f(value.x(), value.y(), value.z(), 1.0f);
  };
  if (image.kernel != scene::Interpolation::kBilinear) {
    // Bicubic and Lanczos-3: 16 or 36 taps per pixel dominate; the kernel per pixel
    // (CopySample's very expressions, so the light field's bits).
    for (; x < x_end; ++x, ++out) border(a * x + bx, c * x + by);
    return;
  }
#if defined(__SSE2__)
  const __m128d ac = _mm_set_pd(c, a), b = _mm_set_pd(by, bx);
  const __m128d lower = _mm_setzero_pd(), upper = _mm_set_pd(y_inner, x_inner);
  const __m128 ones = _mm_set1_ps(1.0f);
  const __m128 alpha = _mm_set_ps(1.0f, 0.0f, 0.0f, 0.0f);
  const __m128 rgb_lanes = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
  // In chunks: first the weights and tap offsets of every pixel (independent
  // short chains), then the taps, so that the out-of-order core overlaps pixels.
  constexpr int kChunk = 32;
  alignas(16) float weights[kChunk][4];
  size_t offsets[kChunk];
  constexpr size_t kBorder = ~size_t{0};
  while (x < x_end) {
    const int count = std::min(kChunk, x_end - x);
    for (int i = 0; i < count; ++i) {
      // (sx, sy) = (a x + bx, c x + by): the scalar expressions, lane by lane.
      const __m128d s = _mm_add_pd(_mm_mul_pd(ac, _mm_set1_pd(static_cast<double>(x + i))), b);
      const int inside =
          _mm_movemask_pd(_mm_and_pd(_mm_cmpge_pd(s, lower), _mm_cmplt_pd(s, upper)));
      const __m128i s0 = _mm_cvttpd_epi32(s);  // (x0, y0): truncation = floor for s >= 0
      const int x0 = _mm_cvtsi128_si32(s0), y0 = _mm_cvtsi128_si32(_mm_srli_si128(s0, 4));
      const size_t offset = static_cast<size_t>(y0) * row_bytes + static_cast<size_t>(x0) * 3;
      offsets[i] = inside == 3 && offset <= last_read ? offset : kBorder;
      // (ax, ay) = (float) (s - s0); weights (1 - ax, ax, 1 - ax, ax) * (1 - ay, 1 - ay, ay,
      // ay) = (w00, w10, w01, w11), BilinearRgb8's products.
      const __m128 f = _mm_cvtpd_ps(_mm_sub_pd(s, _mm_cvtepi32_pd(s0)));  // (ax, ay, 0, 0)
      const __m128 g = _mm_sub_ps(ones, f);                               // (1-ax, 1-ay, ..)
      const __m128 gf = _mm_unpacklo_ps(g, f);                            // (1-ax, ax, 1-ay, ay)
      const __m128 wx = _mm_shuffle_ps(gf, gf, _MM_SHUFFLE(1, 0, 1, 0));
      const __m128 wy = _mm_shuffle_ps(gf, gf, _MM_SHUFFLE(3, 3, 2, 2));
      _mm_store_ps(weights[i], _mm_mul_ps(wx, wy));
    }
    for (int i = 0; i < count; ++i, ++out) {
      if (offsets[i] == kBorder) {
        const __m128d s = _mm_add_pd(_mm_mul_pd(ac, _mm_set1_pd(static_cast<double>(x + i))), b);
        border(_mm_cvtsd_f64(s), _mm_cvtsd_f64(_mm_unpackhi_pd(s, s)));
        continue;
      }
      const __m128 w = _mm_load_ps(weights[i]);
      const __m128 sum = InteriorBilinearSse2(rgb + offsets[i], row_bytes,
                                              _mm_shuffle_ps(w, w, _MM_SHUFFLE(0, 0, 0, 0)),
                                              _mm_shuffle_ps(w, w, _MM_SHUFFLE(1, 1, 1, 1)),
                                              _mm_shuffle_ps(w, w, _MM_SHUFFLE(2, 2, 2, 2)),
                                              _mm_shuffle_ps(w, w, _MM_SHUFFLE(3, 3, 3, 3)));
      _mm_storeu_ps(&(*out)[0], _mm_or_ps(_mm_and_ps(sum, rgb_lanes), alpha));
    }
    x += count;
  }
#else
  for (; x < x_end; ++x, ++out) {
    const double sx = a * x + bx, sy = c * x + by;
    if (sx >= 0 && sy >= 0 && sx < x_inner && sy < y_inner) {
      const int x0 = static_cast<int>(sx), y0 = static_cast<int>(sy);
      const size_t offset = static_cast<size_t>(y0) * row_bytes + static_cast<size_t>(x0) * 3;
      if (offset <= last_read) {
        InteriorBilinearScalar(rgb + offset, row_bytes, static_cast<float>(sx - x0),
                               static_cast<float>(sy - y0), &(*out)[0]);
        continue;
      }
    }
    border(sx, sy);
  }
#endif
}

}  // namespace rayspace::render

#include "render/copy_path.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
// A 256-bit form of the bilinear copy, chosen at run time (the default build
// targets SSE2; GCC and Clang compile a function for AVX2 by attribute).
#if defined(__SSE2__) && defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(RAYSPACE_COPY_PATH_SSE2_ONLY)
#define RAYSPACE_COPY_PATH_AVX2 1
#include <immintrin.h>
#endif

#include "base/error.h"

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

double CopyMipLevel(const Eigen::Matrix<double, 2, 3>& source, double spacing) {
  return MipLevelFor(LargerSingularValue(source.leftCols<2>()) * spacing);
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

#if defined(__SSE2__)
namespace {

constexpr int kChunk = 32;              // pixels per pass (a multiple of 4)
constexpr size_t kBorder = ~size_t{0};  // Chunk::offsets: not an interior pixel

// One output row of the bilinear copy: source pixel (a x + bx, c x + by); an
// interior pixel has 0 <= sx < x_inner, 0 <= sy < y_inner (BilinearRgb8 clamps
// nothing) and its taps' offset at most last_read (the 8-byte reads of both tap
// rows inside the image); the AVX2 form reads 16 bytes per tap row where the
// offset is at most last_read16.
struct RowMap {
  double a, c, bx, by;
  double x_inner, y_inner;
  const uint8_t* rgb;
  size_t row_bytes;
  size_t last_read, last_read16;
  bool clamp = false;  // the colours clamped to [0, 1] (InteriorBilinearAt's `clamp`)
};

// Per pixel of a chunk: BilinearRgb8's weights (w00, w10, w01, w11) and the
// offset of its top-left tap, or kBorder.
struct Chunk {
  alignas(32) float weights[kChunk][4];
  alignas(32) size_t offsets[kChunk];
};

// Bit i for i < count.
inline uint32_t FirstBits(int count) {
  return count >= 32 ? ~uint32_t{0} : (uint32_t{1} << count) - 1;
}

// Chunk lanes i and i + 1 at source pixels (sx, sy): their weights and
// offsets, their border bits into *border.
inline void PrepareLanesSse2(const RowMap& map, __m128d sx, __m128d sy, int i, Chunk* chunk,
                             uint32_t* border) {
  const __m128d zero = _mm_setzero_pd();
  const __m128d x_inner = _mm_set1_pd(map.x_inner), y_inner = _mm_set1_pd(map.y_inner);
  const __m128 ones = _mm_set1_ps(1.0f);
  const int inside =
      _mm_movemask_pd(_mm_and_pd(_mm_and_pd(_mm_cmpge_pd(sx, zero), _mm_cmplt_pd(sx, x_inner)),
                                 _mm_and_pd(_mm_cmpge_pd(sy, zero), _mm_cmplt_pd(sy, y_inner))));
  const __m128i ix = _mm_cvttpd_epi32(sx), iy = _mm_cvttpd_epi32(sy);  // floor for s >= 0
  const __m128 f = _mm_movelh_ps(_mm_cvtpd_ps(_mm_sub_pd(sx, _mm_cvtepi32_pd(ix))),
                                 _mm_cvtpd_ps(_mm_sub_pd(sy, _mm_cvtepi32_pd(iy))));
  const __m128 g = _mm_sub_ps(ones, f);
  const __m128 u = _mm_unpacklo_ps(g, f);  // (1 - ax0, ax0, 1 - ax1, ax1)
  const __m128 v = _mm_unpackhi_ps(g, f);  // (1 - ay0, ay0, 1 - ay1, ay1)
  _mm_store_ps(chunk->weights[i], _mm_mul_ps(_mm_shuffle_ps(u, u, _MM_SHUFFLE(1, 0, 1, 0)),
                                             _mm_shuffle_ps(v, v, _MM_SHUFFLE(1, 1, 0, 0))));
  _mm_store_ps(chunk->weights[i + 1], _mm_mul_ps(_mm_shuffle_ps(u, u, _MM_SHUFFLE(3, 2, 3, 2)),
                                                 _mm_shuffle_ps(v, v, _MM_SHUFFLE(3, 3, 2, 2))));
  const size_t offset0 = static_cast<size_t>(_mm_cvtsi128_si32(iy)) * map.row_bytes +
                         static_cast<size_t>(_mm_cvtsi128_si32(ix)) * 3;
  const size_t offset1 =
      static_cast<size_t>(_mm_cvtsi128_si32(_mm_srli_si128(iy, 4))) * map.row_bytes +
      static_cast<size_t>(_mm_cvtsi128_si32(_mm_srli_si128(ix, 4))) * 3;
  const bool interior0 = (inside & 1) != 0 && offset0 <= map.last_read;
  const bool interior1 = (inside & 2) != 0 && offset1 <= map.last_read;
  chunk->offsets[i] = interior0 ? offset0 : kBorder;
  chunk->offsets[i + 1] = interior1 ? offset1 : kBorder;
  *border |= (interior0 ? 0u : 1u) << i | (interior1 ? 0u : 2u) << i;
}

// Weights and offsets of pixels x .. x + count - 1 (and of the lanes up to the
// next multiple of 4, ignored), two at a time: (sx, sy) by the scalar
// expressions lane by lane (x exact in double), (ax, ay) = (float) (s - floor s),
// weights (1 - ax, ax, 1 - ax, ax) * (1 - ay, 1 - ay, ay, ay). Returns the
// border pixels: bit i for offsets[i] = kBorder.
uint32_t PrepareSse2(const RowMap& map, int x, int count, Chunk* chunk) {
  const __m128d a = _mm_set1_pd(map.a), c = _mm_set1_pd(map.c);
  const __m128d bx = _mm_set1_pd(map.bx), by = _mm_set1_pd(map.by);
  const __m128d two = _mm_set1_pd(2.0);
  __m128d xs = _mm_set_pd(x + 1.0, static_cast<double>(x));
  uint32_t border = 0;
  for (int i = 0; i < count; i += 2, xs = _mm_add_pd(xs, two)) {
    PrepareLanesSse2(map, _mm_add_pd(_mm_mul_pd(a, xs), bx), _mm_add_pd(_mm_mul_pd(c, xs), by), i,
                     chunk, &border);
  }
  return border & FirstBits(count);
}

// PrepareSse2 at given source pixels sx[i], sy[i] (count rounded up to even
// entries readable).
uint32_t PrepareAtSse2(const RowMap& map, const double* sx, const double* sy, int count,
                       Chunk* chunk) {
  uint32_t border = 0;
  for (int i = 0; i < count; i += 2) {
    PrepareLanesSse2(map, _mm_loadu_pd(sx + i), _mm_loadu_pd(sy + i), i, chunk, &border);
  }
  return border & FirstBits(count);
}

// (r, g, b, 1) of interior pixel i of a chunk.
inline void InteriorPixelSse2(const RowMap& map, const Chunk& chunk, int i, cv::Vec4f* out) {
  const __m128 w = _mm_load_ps(chunk.weights[i]);
  const __m128 sum = InteriorBilinearSse2(
      map.rgb + chunk.offsets[i], map.row_bytes, _mm_shuffle_ps(w, w, _MM_SHUFFLE(0, 0, 0, 0)),
      _mm_shuffle_ps(w, w, _MM_SHUFFLE(1, 1, 1, 1)), _mm_shuffle_ps(w, w, _MM_SHUFFLE(2, 2, 2, 2)),
      _mm_shuffle_ps(w, w, _MM_SHUFFLE(3, 3, 3, 3)));
  const __m128 rgb_lanes = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
  __m128 value = _mm_or_ps(_mm_and_ps(sum, rgb_lanes), _mm_set_ps(1, 0, 0, 0));
  if (map.clamp) value = _mm_min_ps(_mm_set1_ps(1.0f), _mm_max_ps(_mm_setzero_ps(), value));
  _mm_storeu_ps(&(*out)[0], value);
}

// out[i] for the chunk's interior pixels i < count.
void InteriorSse2(const RowMap& map, const Chunk& chunk, int count, cv::Vec4f* out) {
  for (int i = 0; i < count; ++i) {
    if (chunk.offsets[i] != kBorder) InteriorPixelSse2(map, chunk, i, out + i);
  }
}

#if defined(RAYSPACE_COPY_PATH_AVX2)
// The AVX2 forms where the CPU has them, unless RAYSPACE_NO_AVX2 is set (the
// SSE2 forms give the same bits; tests/e2e/demo_test.cc compares the two).
bool HasAvx2() {
  static const bool has =
      __builtin_cpu_supports("avx2") && std::getenv("RAYSPACE_NO_AVX2") == nullptr;
  return has;
}

// What four lanes' source rows give (PrepareLanesAvx2): whether they lie in
// [0, y_inner), their fractions ay and 1 - ay, and the rows' byte offsets.
struct RowsAvx2 {
  __m256d inside;
  __m128 ay, gy;
  __m256i offset;
};

__attribute__((target("avx2"), always_inline)) inline RowsAvx2 RowsOfAvx2(const RowMap& map,
                                                                          __m256d sy) {
  const __m256d zero = _mm256_setzero_pd();
  const __m256d y_inner = _mm256_set1_pd(map.y_inner);
  const __m256i row_bytes = _mm256_set1_epi64x(static_cast<int64_t>(map.row_bytes));
  const __m128i iy = _mm256_cvttpd_epi32(sy);  // floor for s >= 0
  const __m128 ay = _mm256_cvtpd_ps(_mm256_sub_pd(sy, _mm256_cvtepi32_pd(iy)));
  return {
      _mm256_and_pd(_mm256_cmp_pd(sy, zero, _CMP_GE_OQ), _mm256_cmp_pd(sy, y_inner, _CMP_LT_OQ)),
      ay, _mm_sub_ps(_mm_set1_ps(1.0f), ay),
      _mm256_mul_epu32(_mm256_cvtepi32_epi64(iy), row_bytes)};
}

// Chunk lanes i .. i + 3 at source pixels (sx, rows' sy), four in 256-bit
// registers: their weights and offsets, their border bits into *border_bits.
__attribute__((target("avx2"), always_inline)) inline void PrepareLanesAvx2(const RowMap& map,
                                                                            __m256d sx,
                                                                            const RowsAvx2& rows,
                                                                            int i, Chunk* chunk,
                                                                            uint32_t* border_bits) {
  const __m256d zero = _mm256_setzero_pd();
  const __m256d x_inner = _mm256_set1_pd(map.x_inner);
  const __m128 ones = _mm_set1_ps(1.0f);
  const __m256i last_read = _mm256_set1_epi64x(static_cast<int64_t>(map.last_read));
  const __m256i border = _mm256_set1_epi64x(-1);  // kBorder
  const __m256d inside = _mm256_and_pd(
      _mm256_and_pd(_mm256_cmp_pd(sx, zero, _CMP_GE_OQ), _mm256_cmp_pd(sx, x_inner, _CMP_LT_OQ)),
      rows.inside);
  const __m128i ix = _mm256_cvttpd_epi32(sx);  // floor for s >= 0
  const __m128 ax = _mm256_cvtpd_ps(_mm256_sub_pd(sx, _mm256_cvtepi32_pd(ix)));
  const __m128 gx = _mm_sub_ps(ones, ax);
  __m128 w00 = _mm_mul_ps(gx, rows.gy), w10 = _mm_mul_ps(ax, rows.gy);
  __m128 w01 = _mm_mul_ps(gx, rows.ay), w11 = _mm_mul_ps(ax, rows.ay);
  _MM_TRANSPOSE4_PS(w00, w10, w01, w11);  // now pixel i + k's (w00, w10, w01, w11) in row k
  _mm_store_ps(chunk->weights[i], w00);
  _mm_store_ps(chunk->weights[i + 1], w10);
  _mm_store_ps(chunk->weights[i + 2], w01);
  _mm_store_ps(chunk->weights[i + 3], w11);
  const __m256i x0 = _mm256_cvtepi32_epi64(ix);
  const __m256i offset =
      _mm256_add_epi64(rows.offset, _mm256_add_epi64(x0, _mm256_add_epi64(x0, x0)));
  const __m256i interior =
      _mm256_andnot_si256(_mm256_cmpgt_epi64(offset, last_read), _mm256_castpd_si256(inside));
  _mm256_store_si256(reinterpret_cast<__m256i*>(chunk->offsets + i),
                     _mm256_blendv_epi8(border, offset, interior));
  *border_bits |= static_cast<uint32_t>(~_mm256_movemask_pd(_mm256_castsi256_pd(interior)) & 15)
                  << i;
}

// PrepareSse2 four pixels at a time in 256-bit registers: the same double and
// float operations per lane (the target is AVX2 alone, without FMA: nothing is
// contracted), the offsets in 64-bit lanes (row_bytes < 2^32). kConstantY: c = 0
// and by != 0, so c x + by = by exactly and what depends on sy alone is computed
// once.
template <bool kConstantY>
__attribute__((target("avx2"), always_inline)) inline uint32_t PrepareAvx2Loop(const RowMap& map,
                                                                               int x, int count,
                                                                               Chunk* chunk) {
  const __m256d a = _mm256_set1_pd(map.a), c = _mm256_set1_pd(map.c);
  const __m256d bx = _mm256_set1_pd(map.bx), by = _mm256_set1_pd(map.by);
  const __m256d four = _mm256_set1_pd(4.0);
  __m256d xs = _mm256_setr_pd(x, x + 1.0, x + 2.0, x + 3.0);
  uint32_t border_bits = 0;
  const RowsAvx2 constant_rows = RowsOfAvx2(map, by);  // (used with kConstantY)
  for (int i = 0; i < count; i += 4, xs = _mm256_add_pd(xs, four)) {
    const __m256d sx = _mm256_add_pd(_mm256_mul_pd(a, xs), bx);
    if (kConstantY) {
      PrepareLanesAvx2(map, sx, constant_rows, i, chunk, &border_bits);
    } else {
      const __m256d sy = _mm256_add_pd(_mm256_mul_pd(c, xs), by);
      PrepareLanesAvx2(map, sx, RowsOfAvx2(map, sy), i, chunk, &border_bits);
    }
  }
  return border_bits & FirstBits(count);
}

// PrepareAvx2 at given source pixels sx[i], sy[i] (count rounded up to a
// multiple of 4 entries readable).
__attribute__((target("avx2"))) uint32_t PrepareAtAvx2(const RowMap& map, const double* sx,
                                                       const double* sy, int count, Chunk* chunk) {
  uint32_t border_bits = 0;
  for (int i = 0; i < count; i += 4) {
    PrepareLanesAvx2(map, _mm256_loadu_pd(sx + i), RowsOfAvx2(map, _mm256_loadu_pd(sy + i)), i,
                     chunk, &border_bits);
  }
  return border_bits & FirstBits(count);
}

__attribute__((target("avx2"))) uint32_t PrepareAvx2(const RowMap& map, int x, int count,
                                                     Chunk* chunk) {
  if (map.c == 0 && map.by != 0) return PrepareAvx2Loop<true>(map, x, count, chunk);
  return PrepareAvx2Loop<false>(map, x, count, chunk);
}

// 16 bytes at p0 in the low lane, 16 at p1 in the high one.
__attribute__((target("avx2"), always_inline)) inline __m256i LoadRows(const uint8_t* p0,
                                                                       const uint8_t* p1) {
  return _mm256_inserti128_si256(
      _mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p0))),
      _mm_loadu_si128(reinterpret_cast<const __m128i*>(p1)), 1);
}

// InteriorSse2 with two pixels per 256-bit register (pixel i in the low lane,
// i + 1 in the high one) where both read 16 bytes per tap row inside the image:
// the same float products and sums per lane, so the same bits.
__attribute__((target("avx2"))) void InteriorAvx2(const RowMap& map, const Chunk& chunk, int count,
                                                  cv::Vec4f* out) {
  // Per lane: taps (x0, y) and (x0 + 1, y) as 32-bit integers from bytes 0..3
  // and 3..6 of the row's 16 bytes.
  const __m256i left = _mm256_setr_epi8(0, -1, -1, -1, 1, -1, -1, -1, 2, -1, -1, -1, 3, -1, -1, -1,
                                        0, -1, -1, -1, 1, -1, -1, -1, 2, -1, -1, -1, 3, -1, -1, -1);
  const __m256i right =
      _mm256_setr_epi8(3, -1, -1, -1, 4, -1, -1, -1, 5, -1, -1, -1, 6, -1, -1, -1, 3, -1, -1, -1, 4,
                       -1, -1, -1, 5, -1, -1, -1, 6, -1, -1, -1);
  const __m256 scale = _mm256_set1_ps(1.0f / 255.0f), ones = _mm256_set1_ps(1.0f);
  int i = 0;
  for (; i + 1 < count; i += 2) {
    const size_t o0 = chunk.offsets[i], o1 = chunk.offsets[i + 1];
    if (o0 > map.last_read16 || o1 > map.last_read16) {
      if (o0 != kBorder) InteriorPixelSse2(map, chunk, i, out + i);
      if (o1 != kBorder) InteriorPixelSse2(map, chunk, i + 1, out + i + 1);
      continue;
    }
    const __m256i top = LoadRows(map.rgb + o0, map.rgb + o1);
    const __m256i bottom = LoadRows(map.rgb + o0 + map.row_bytes, map.rgb + o1 + map.row_bytes);
    const __m256 t00 = _mm256_cvtepi32_ps(_mm256_shuffle_epi8(top, left));
    const __m256 t10 = _mm256_cvtepi32_ps(_mm256_shuffle_epi8(top, right));
    const __m256 t01 = _mm256_cvtepi32_ps(_mm256_shuffle_epi8(bottom, left));
    const __m256 t11 = _mm256_cvtepi32_ps(_mm256_shuffle_epi8(bottom, right));
    const __m256 w = _mm256_load_ps(chunk.weights[i]);  // pixel i's weights, then i + 1's
    __m256 sum = _mm256_mul_ps(_mm256_shuffle_ps(w, w, _MM_SHUFFLE(0, 0, 0, 0)), t00);
    sum = _mm256_add_ps(sum, _mm256_mul_ps(_mm256_shuffle_ps(w, w, _MM_SHUFFLE(1, 1, 1, 1)), t10));
    sum = _mm256_add_ps(sum, _mm256_mul_ps(_mm256_shuffle_ps(w, w, _MM_SHUFFLE(2, 2, 2, 2)), t01));
    sum = _mm256_add_ps(sum, _mm256_mul_ps(_mm256_shuffle_ps(w, w, _MM_SHUFFLE(3, 3, 3, 3)), t11));
    __m256 value = _mm256_blend_ps(_mm256_mul_ps(sum, scale), ones, 0x88);
    if (map.clamp) value = _mm256_min_ps(ones, _mm256_max_ps(_mm256_setzero_ps(), value));
    _mm256_storeu_ps(&out[i][0], value);
  }
  if (i < count && chunk.offsets[i] != kBorder) InteriorPixelSse2(map, chunk, i, out + i);
}
#endif

}  // namespace
#endif

namespace {

#if defined(RAYSPACE_COPY_PATH_AVX2)
// source_image_internal::SeparableSum with a tap's r, g, b (and the next byte,
// ignored) in the four double lanes of one 256-bit register: the same products
// and sums per channel in the same order, so the same bits.
template <size_t N>
__attribute__((target("avx2"))) Eigen::Vector3f SeparableSumAvx2(const uint8_t* rgb, int width,
                                                                 int height, int x0, int y0,
                                                                 const std::array<double, N>& wx,
                                                                 const std::array<double, N>& wy) {
  const source_image_internal::SeparableTaps<N> taps(width, height, x0, y0);
  if (!taps.wide_reads) {
    return source_image_internal::SeparableSum<N>(rgb, width, height, x0, y0, wx, wy);
  }
  __m256d sum = _mm256_setzero_pd();
  for (size_t i = 0; i < N; ++i) {
    const uint8_t* p = taps.Row(rgb, height, y0, i);
    __m256d row = _mm256_setzero_pd();
    for (size_t j = 0; j < N; ++j) {
      int32_t bytes;
      std::memcpy(&bytes, p + taps.columns[j], 4);
      const __m256d tap = _mm256_cvtepi32_pd(_mm_cvtepu8_epi32(_mm_cvtsi32_si128(bytes)));
      row = _mm256_add_pd(row, _mm256_mul_pd(_mm256_set1_pd(wx[j]), tap));
    }
    sum = _mm256_add_pd(sum, _mm256_mul_pd(_mm256_set1_pd(wy[i]), row));
  }
  alignas(32) double lanes[4];
  _mm256_store_pd(lanes, sum);
  return source_image_internal::SeparableColour(lanes);
}
#endif

// CopyRow for bicubic (N = 4) and Lanczos-3 (N = 6): CopySample's rule and
// source_image_internal::Separable's steps per pixel, an axis's weights kept
// while its fraction repeats bit for bit (a placement without rotation: sy's
// along the row, sx's while sx stays in one binade), so SampleRgb8's bits.
template <size_t N>
void CopyRowSeparable(const PinnedViewImage& image, double a, double c, double bx, double by,
                      int x_begin, int x_end, const cv::Vec4f& outside, cv::Vec4f* out,
                      std::array<double, N> (*weights)(double)) {
  const double x_max = image.width - 0.5, y_max = image.height - 0.5;
  const double x_last = image.width - 1, y_last = image.height - 1;
  // The fractions whose weights wx and wy hold, as bits (-0 is not +0 here).
  uint64_t tx_kept = std::bit_cast<uint64_t>(std::numeric_limits<double>::quiet_NaN());
  uint64_t ty_kept = tx_kept;
  std::array<double, N> wx{}, wy{};
  auto* sum = &source_image_internal::SeparableSum<N>;
#if defined(RAYSPACE_COPY_PATH_AVX2)
  if (HasAvx2()) sum = &SeparableSumAvx2<N>;
#endif
  for (int x = x_begin; x < x_end; ++x, ++out) {
    double sx = a * x + bx, sy = c * x + by;
    if (!(sx >= -0.5 && sy >= -0.5 && sx <= x_max && sy <= y_max)) {
      *out = outside;
      continue;
    }
    sx = std::clamp(sx, 0.0, x_last);
    sy = std::clamp(sy, 0.0, y_last);
    const int x0 = static_cast<int>(sx), y0 = static_cast<int>(sy);  // floor: sx, sy >= 0
    const double tx = sx - x0, ty = sy - y0;
    if (std::bit_cast<uint64_t>(tx) != tx_kept) {
      wx = weights(tx);
      tx_kept = std::bit_cast<uint64_t>(tx);
    }
    if (std::bit_cast<uint64_t>(ty) != ty_kept) {
      wy = weights(ty);
      ty_kept = std::bit_cast<uint64_t>(ty);
    }
    const Eigen::Vector3f value = sum(image.rgb, image.width, image.height, x0, y0, wx, wy);
    *out = cv::Vec4f(value.x(), value.y(), value.z(), 1.0f);
  }
}

// CopyRow through the pyramid at `level` > 0: CopySample's rule per pixel, the
// blend of levels chosen once.
void CopyRowMip(const PinnedViewImage& image, double a, double c, double bx, double by, int x_begin,
                int x_end, double level, const cv::Vec4f& outside, cv::Vec4f* out) {
  const MipBlend blend = BlendFor(*image.pyramid, level);
  const double x_max = image.width - 0.5, y_max = image.height - 0.5;
  for (int x = x_begin; x < x_end; ++x, ++out) {
    const double sx = a * x + bx, sy = c * x + by;
    if (!(sx >= -0.5 && sy >= -0.5 && sx <= x_max && sy <= y_max)) {
      *out = outside;
      continue;
    }
    const Eigen::Vector3f value = SampleMip(image.kernel, blend, sx, sy);
    *out = cv::Vec4f(value.x(), value.y(), value.z(), 1.0f);
  }
}

}  // namespace

void CopyRow(const PinnedViewImage& image, const Eigen::Matrix<double, 2, 3>& source, double y,
             int x_begin, int x_end, const cv::Vec4f& outside, cv::Vec4f* out, double level) {
  // The source pixel is affine in x along the row: sx = a x + bx, sy = c x + by.
  const double a = source(0, 0), c = source(1, 0);
  const double bx = source(0, 1) * y + source(0, 2), by = source(1, 1) * y + source(1, 2);
  if (level > 0 && image.pyramid != nullptr) {
    CopyRowMip(image, a, c, bx, by, x_begin, x_end, level, outside, out);
    return;
  }
  const double x_max = image.width - 0.5, y_max = image.height - 0.5;
  const uint8_t* rgb = image.rgb;
  // CopySample's rule and the image's kernel per pixel.
  auto border = [&](double sx, double sy, cv::Vec4f* pixel) {
    if (!(sx >= -0.5 && sy >= -0.5 && sx <= x_max && sy <= y_max)) {
      *pixel = outside;
      return;
    }
    const Eigen::Vector3f value = SampleRgb8(image.kernel, rgb, image.width, image.height, sx, sy);
    *pixel = cv::Vec4f(value.x(), value.y(), value.z(), 1.0f);
  };
  // Interior: 0 <= sx < width - 1 and 0 <= sy < height - 1 (BilinearRgb8 clamps
  // nothing there), and the taps' 8-byte reads (two pixels and two bytes past
  // them) inside the image.
  const double x_inner = image.width - 1, y_inner = image.height - 1;
  const size_t row_bytes = static_cast<size_t>(image.width) * 3;
  const size_t total_bytes = row_bytes * static_cast<size_t>(image.height);
  if (image.kernel == scene::Interpolation::kBicubic) {
    CopyRowSeparable<4>(image, a, c, bx, by, x_begin, x_end, outside, out,
                        &source_image_internal::CubicWeights);
    return;
  }
  if (image.kernel == scene::Interpolation::kLanczos3) {
    CopyRowSeparable<6>(image, a, c, bx, by, x_begin, x_end, outside, out,
                        &source_image_internal::Lanczos3Weights);
    return;
  }
  if (total_bytes < row_bytes + 8) {  // too small for the 8-byte reads: BilinearRgb8 per pixel
    for (int x = x_begin; x < x_end; ++x, ++out) border(a * x + bx, c * x + by, out);
    return;
  }
  const size_t last_read = total_bytes - row_bytes - 8;
#if defined(__SSE2__)
  // In chunks: the weights and tap offsets of every pixel, then the interior
  // pixels' taps (no branch on the border inside), then the border pixels.
  bool avx2 = false;
#if defined(RAYSPACE_COPY_PATH_AVX2)
  avx2 = HasAvx2() && total_bytes >= row_bytes + 16 && row_bytes <= 0xffffffffu;
#endif
  const RowMap map{a,       c,   bx,        by,        x_inner,
                   y_inner, rgb, row_bytes, last_read, avx2 ? total_bytes - row_bytes - 16 : 0};
  Chunk chunk;
  for (int x = x_begin; x < x_end; x += kChunk, out += kChunk) {
    const int count = std::min(kChunk, x_end - x);
    uint32_t border_pixels;
#if defined(RAYSPACE_COPY_PATH_AVX2)
    if (avx2) {
      border_pixels = PrepareAvx2(map, x, count, &chunk);
      InteriorAvx2(map, chunk, count, out);
    } else {
      border_pixels = PrepareSse2(map, x, count, &chunk);
      InteriorSse2(map, chunk, count, out);
    }
#else
    border_pixels = PrepareSse2(map, x, count, &chunk);
    InteriorSse2(map, chunk, count, out);
#endif
    for (; border_pixels != 0; border_pixels &= border_pixels - 1) {
      const int i = std::countr_zero(border_pixels);
      const double xi = x + i;
      border(a * xi + bx, c * xi + by, out + i);
    }
  }
#else
  for (int x = x_begin; x < x_end; ++x, ++out) {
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
    border(sx, sy, out);
  }
#endif
}

uint32_t InteriorBilinearAt(const uint8_t* rgb, int width, int height, const double* sx,
                            const double* sy, int count, cv::Vec4f* out, bool clamp) {
  RAYSPACE_CHECK(count >= 0 && count <= kBilinearAtMax, "InteriorBilinearAt of " << count);
  const uint32_t all = count >= 32 ? ~uint32_t{0} : (uint32_t{1} << count) - 1;
  const size_t row_bytes = static_cast<size_t>(width) * 3;
  const size_t total_bytes = row_bytes * static_cast<size_t>(height);
  if (width < 2 || height < 2 || total_bytes < row_bytes + 8) return all;
  const size_t last_read = total_bytes - row_bytes - 8;
  const double x_inner = width - 1, y_inner = height - 1;
#if defined(__SSE2__)
  bool avx2 = false;
#if defined(RAYSPACE_COPY_PATH_AVX2)
  avx2 = HasAvx2() && total_bytes >= row_bytes + 16 && row_bytes <= 0xffffffffu;
#endif
  const RowMap map{0,       0,   0,         0,         x_inner,
                   y_inner, rgb, row_bytes, last_read, avx2 ? total_bytes - row_bytes - 16 : 0,
                   clamp};
  Chunk chunk;
  uint32_t border;
#if defined(RAYSPACE_COPY_PATH_AVX2)
  if (avx2) {
    border = PrepareAtAvx2(map, sx, sy, count, &chunk);
    InteriorAvx2(map, chunk, count, out);
    return border;
  }
#endif
  border = PrepareAtSse2(map, sx, sy, count, &chunk);
  InteriorSse2(map, chunk, count, out);
  return border;
#else
  uint32_t border = 0;
  for (int i = 0; i < count; ++i) {
    if (sx[i] >= 0 && sy[i] >= 0 && sx[i] < x_inner && sy[i] < y_inner) {
      const int x0 = static_cast<int>(sx[i]), y0 = static_cast<int>(sy[i]);
      const size_t offset = static_cast<size_t>(y0) * row_bytes + static_cast<size_t>(x0) * 3;
      if (offset <= last_read) {
        InteriorBilinearScalar(rgb + offset, row_bytes, static_cast<float>(sx[i] - x0),
                               static_cast<float>(sy[i] - y0), &out[i][0]);
        for (int c = 0; c < 4 && clamp; ++c) out[i][c] = std::min(std::max(out[i][c], 0.0f), 1.0f);
        continue;
      }
    }
    border |= uint32_t{1} << i;
  }
  return border;
#endif
}

}  // namespace rayspace::render

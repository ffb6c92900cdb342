// Internal to lightfield/ (not installed, not for other modules): LightField's state
// and the steps its .cc files share. Where each step of light_field.h lives:
//   light_field.cc            the constructor (validation, this state) and the public API
//   view_geometry.h           a view's flattened camera: CamToPixel, InsideImage, AngleBetween
//   image_cache.h/.cc         decoded colour and depth blocks in an LRU (ImageCache, Pinned)
//   footprints.h/.cc          step 1, candidate views from footprints on the plane
//   depth_intersection.h/.cc  steps 2 and 4, a ray against one view's depth map
//   view_selection.cc         steps 2 to 5 per ray: Select, RankOnPlane, RankOnNearestHit,
//                             RankByConsensus, RankAtInfinity, Weigh, Blend
//   plane_spans.cc            the plane proxy along SampleSpans' runs: PlaneSegment,
//                             PlanTriangle, PlaneTriangleRun, PlaneGridSpan
//   depth_spans.cc            the depth-map proxy along SampleSpans' runs: DepthSpans,
//                             PlanDepthTriangle, DepthTriangleSpan, LocalDepthHit
//   vertex_table.h            Select's answers at mesh-vertex rays over one render
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "calib/sequence.h"
#include "glc/ray.h"
#include "lightfield/footprints.h"
#include "lightfield/image_cache.h"
#include "lightfield/light_field.h"
#include "lightfield/vertex_table.h"
#include "lightfield/view_geometry.h"
#include "render/copy_path.h"
#include "render/mip_pyramid.h"
#include "render/ray_span.h"
#include "render/source_image.h"
#include "scene/radiance.h"

namespace rayspace::lightfield {

// Four doubles (a GCC vector: one AVX register, or two SSE2 ones) and their
// comparison masks, for the depth-map spans' first pass (PlaneCrossings, AnchorCrossings):
// those are compiled for both and take one by the CPU at load time
// (target_clones; no FMA: the same operations, so the same bits, either way).
using Double4 = double __attribute__((vector_size(32)));
using Mask4 = int64_t __attribute__((vector_size(32)));
// (-DRAYSPACE_AVX_CLONES= builds the SSE2 code alone.)
#if !defined(RAYSPACE_AVX_CLONES)
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define RAYSPACE_AVX_CLONES __attribute__((target_clones("avx", "default")))
#else
#define RAYSPACE_AVX_CLONES
#endif
#endif

// The vertex tables' rounding (depth_spans.cc): v rounded to 24
// significant bits, half away from zero: with v = m 2^e, m in [0.5, 1) (frexp),
// round(m 2^24) 2^(e - 24); 0, inf and NaN unchanged.
double RoundToVertexBits(double v);
// A vertex ray's key in the vertex tables: its origin xyz and direction xyz,
// each RoundToVertexBits; and the ray of a key.
std::array<double, 6> VertexKey(const glc::Ray& ray);
inline glc::Ray RayOfVertexKey(const std::array<double, 6>& key) {
  return {Eigen::Vector3d(key[0], key[1], key[2]), Eigen::Vector3d(key[3], key[4], key[5])};
}

#if defined(__SSE2__)
// The bilinear colour (lanes r, g, b and scratch) of an 8-bit RGB image at pixel
// (x, y) where its four taps are inside the image: render::AddBilinearRgb8's
// fast case, the same bits. False elsewhere (nothing read).
inline bool InteriorBilinear(const uint8_t* rgb, int width, int height, double x, double y,
                             __m128* value) {
  if (!(x >= 0 && y >= 0 && x < width - 1 && y < height - 1)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const size_t row_bytes = static_cast<size_t>(width) * 3;
  const size_t offset = static_cast<size_t>(y0) * row_bytes + static_cast<size_t>(x0) * 3;
  if (offset + row_bytes + 8 > row_bytes * static_cast<size_t>(height)) return false;
  const float ax = static_cast<float>(x - x0), ay = static_cast<float>(y - y0);
  const float w00 = (1 - ax) * (1 - ay), w10 = ax * (1 - ay), w01 = (1 - ax) * ay, w11 = ax * ay;
  *value = render::InteriorBilinearSse2(rgb + offset, row_bytes, _mm_set1_ps(w00), _mm_set1_ps(w10),
                                        _mm_set1_ps(w01), _mm_set1_ps(w11));
  return true;
}
#endif

// One view's bilinear samples of a run straight into its output row (the
// RGBA rows of SampleSpansRgba): CopyRow's kernel (render::InteriorBilinearAt)
// at view pixels (sx[i], sy[i]) for i < n where use[i], clamped to [0, 1] as
// the per-sample path clamps (the same bits), and other(i) for the samples it
// does not write. sx and sy hold n rounded up to a multiple of 4 entries.
// other(i) writes row[i] with values in [0, 1] (or NaN): what a clamp after it
// would leave as they are.
template <typename Other>
void BilinearIntoRow(const uint8_t* rgb, int width, int height, const double* sx, const double* sy,
                     const uint8_t* use, size_t n, cv::Vec4f* row, Other&& other) {
  static_assert(render::kBilinearAtMax == 32);
  for (size_t begin = 0; begin < n; begin += render::kBilinearAtMax) {
    const int count = static_cast<int>(std::min<size_t>(render::kBilinearAtMax, n - begin));
    uint32_t others = render::InteriorBilinearAt(rgb, width, height, sx + begin, sy + begin, count,
                                                 row + begin, /*clamp=*/true);
#if defined(__SSE2__)
    if (count == 32) {  // the samples not used: bytes equal to 0
      const __m128i zero = _mm_setzero_si128();
      const auto* bytes = reinterpret_cast<const __m128i*>(use + begin);
      const uint32_t low =
          static_cast<uint32_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_loadu_si128(bytes), zero)));
      const uint32_t high = static_cast<uint32_t>(
          _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_loadu_si128(bytes + 1), zero)));
      others |= low | high << 16;
    } else {
      for (int k = 0; k < count; ++k) others |= static_cast<uint32_t>(use[begin + k] == 0) << k;
    }
#else
    for (int k = 0; k < count; ++k) others |= static_cast<uint32_t>(use[begin + k] == 0) << k;
#endif
    for (uint32_t left = others; left != 0; left &= left - 1) {
      other(begin + static_cast<size_t>(std::countr_zero(left)));
    }
  }
}

// A triangle's views with k > 1 (PlanTriangle, PlanDepthTriangle): `view`
// into the ascending views[0 .. *count); false if that needs more than N.
template <size_t N>
bool AddToViewUnion(int view, std::array<int, N>& views, size_t* count) {
  const auto end = views.begin() + *count;
  const auto place = std::lower_bound(views.begin(), end, view);
  if (place != end && *place == view) return true;
  if (*count == N) return false;
  std::copy_backward(place, end, end + 1);
  *place = view;
  ++*count;
  return true;
}

// True if every view of a union that some vertex does not blend (weight 0
// there) weighs at most `bound` at the others (weights[corner][view]).
template <size_t N>
bool EnteringViewsAreLight(const std::array<std::array<double, N>, 3>& weights, size_t count,
                           double bound) {
  for (size_t j = 0; j < count; ++j) {
    const double w0 = weights[0][j], w1 = weights[1][j], w2 = weights[2][j];
    const bool everywhere = w0 > 0 && w1 > 0 && w2 > 0;
    if (!everywhere && std::max({w0, w1, w2}) > bound) return false;
  }
  return true;
}

struct LightField::Impl {
  // From a validated sequence and options (see LightField's constructor).
  Impl(const calib::Sequence& sequence, const LightFieldOptions& options);

  calib::Sequence sequence;
  LightFieldOptions options;  // plane.normal of unit length
  std::vector<ViewGeometry> geometry;
  // Candidate pre-selection (footprints.h).
  FootprintGrid footprints;
  // Decoded blocks (key = 2 * view + 0 colour / 1 depth).
  ImageCache cache;

  // --- View selection (view_selection.cc) ---

  // One view's sample for a ray: scene point, angle, colour source pixel.
  struct Candidate {
    int view = -1;
    double angle = 0;
    double t = 0;           // ray parameter of the scene point
    Eigen::Vector2d pixel;  // in the view
  };
  // What answered a ray that the depth-map proxy found no surface for.
  enum class Fallback { kNone, kPlane, kInfinity };
  // kPlane: the plane answered (options.plane_fallback); kInfinity: the views'
  // background at infinity (RankAtInfinity).
  Fallback Select(const glc::Ray& ray, Pinned& pinned, std::vector<Candidate>& chosen,
                  std::vector<double>& weights) const;
  // The candidates that see the ray's intersection with the plane, into `ranked`.
  void RankOnPlane(const glc::Ray& ray, std::span<const int> candidates,
                   std::vector<Candidate>& ranked) const;
  // kDepthMaps, step 2: the views (in pre-rank `order`, best first) that see the
  // ray's first surface, with their hits, into `ranked`. RankOnNearestHit (exact
  // maps): the nearest valid hit wins; RankByConsensus (estimated maps): the hit
  // that most of the best views agree on.
  void RankOnNearestHit(const glc::Ray& ray, std::span<const std::pair<double, int>> order,
                        Pinned& pinned, std::vector<Candidate>& ranked) const;
  void RankByConsensus(const glc::Ray& ray, std::span<const std::pair<double, int>> order,
                       Pinned& pinned, std::vector<Candidate>& ranked) const;
  // Whether the depth-map proxy takes the consensus of the views' hits (every
  // view's map is estimated, and options.consensus_views > 0).
  bool consensus = false;
  // kDepthMaps, a ray that meets no surface: the views that saw nothing where the
  // point at infinity in the ray's direction projects, into `ranked` (see the
  // file comment of light_field.h, step 4).
  void RankAtInfinity(const glc::Ray& ray, Pinned& pinned, std::vector<Candidate>& ranked) const;
  // The views whose depth maps are exact (no confidence map: 0 = no surface,
  // calib/sequence.h), ascending, and the sequence's scale (RMS distance of the
  // view centres from their mean; 1 if that is 0), RankAtInfinity's length unit.
  std::vector<int> exact_depth_views;
  double view_spread = 1;
  // Select's last step: the k best of `ranked` (partially sorted in place) and
  // their ULR weights.
  void Weigh(std::vector<Candidate>& ranked, std::vector<Candidate>& chosen,
             std::vector<double>& weights) const;
  // The colour of the chosen views blended (Sample's answer for one ray).
  scene::RaySample Blend(Pinned& pinned, const std::vector<Candidate>& chosen,
                         const std::vector<double>& weights) const;

  // --- Batch statistics (light_field.cc) ---

  // Per batch: the rays the plane answered and those answered at infinity.
  struct FallbackCounts {
    int64_t plane = 0, infinity = 0;
    void Add(Fallback fallback) {
      plane += fallback == Fallback::kPlane ? 1 : 0;
      infinity += fallback == Fallback::kInfinity ? 1 : 0;
    }
  };
  // Adds a batch's fallbacks and its samples that no view sees to the totals.
  void CountBatch(std::span<const scene::RaySample> out, const FallbackCounts& counts) const;
  void AddToTotals(int64_t unseen, const FallbackCounts& counts) const;
  // What FinishRgba counts of rows: samples of alpha 0 (unseen) and of alpha
  // other than 1 (translucent).
  struct RowTally {
    int64_t unseen = 0, translucent = 0;
  };
  // SampleSpansRgba's end: the answers in out of the spans not written into
  // their rows (written[s] = 0), and the batch's counts (CountBatch's, of the
  // rows; with `written_tally`, the written spans' are that, not counted
  // again); true if every row's alpha is 1 (SampleSpansRgba's result).
  bool FinishRgba(std::span<const render::RaySpan> spans, std::span<const scene::RaySample> out,
                  std::span<float* const> rgba, std::span<const uint8_t> written,
                  const FallbackCounts& fallbacks, const RowTally* written_tally = nullptr) const;
  mutable std::atomic<int64_t> plane_fallbacks{0}, infinity_rays{0}, unseen_rays{0};

  // --- The plane proxy along SampleSpans' runs (plane_spans.cc) ---

  // Rays of consecutive spans along one sub-row, and their x.
  struct Segment {
    std::vector<glc::Ray> rays;
    std::vector<double> x;
  };
  // The plane proxy along a segment (see SampleSpans).
  void PlaneSegment(const Segment& segment, Pinned& pinned, std::span<scene::RaySample> out) const;
  // The plane proxy over a whole mesh triangle (see SampleSpans): the views its
  // three vertices blend (k = 1: if they agree; k > 1: their union, see
  // PlanTriangle), with their weights as linear functions of the output pixel
  // (barycentric interpolation of the vertices' weights).
  static constexpr size_t kMaxTriangleViews = 8;
  // With k > 1 a triangle blends the union of its vertices' views while a view
  // that some vertex does not blend weighs at most this at the others
  // (PlanTriangle, PlanDepthTriangle).
  static constexpr double kMaxEnteringWeight = 0.25;
  // Functions of the offset (dx, dy) of an output pixel from the triangle's
  // first vertex: affine {c, c_x, c_y} and quadratic {c, c_x, c_y, c_xx, c_xy, c_yy}.
  using Affine2 = std::array<double, 3>;
  using Quadratic2 = std::array<double, 6>;
  // The affine function f . q of the output pixel q = (x, y, 1), as a function of
  // the offset from q0; the product of two affine functions.
  static Affine2 AffineAt(const Eigen::RowVector3d& f, const Eigen::Vector3d& q0) {
    return {f.dot(q0), f.x(), f.y()};
  }
  static Quadratic2 Product(const Affine2& f, const Affine2& g) {
    return {f[0] * g[0], f[0] * g[1] + f[1] * g[0], f[0] * g[2] + f[2] * g[0],
            f[1] * g[1], f[1] * g[2] + f[2] * g[1], f[2] * g[2]};
  }
  // One of those functions along an output row dy below the first vertex, in
  // xi = x - (the first vertex's x): f0 + xi (f1 + xi f2).
  struct AlongRow {
    double f0, f1, f2;
    double At(double xi) const { return f0 + xi * (f1 + xi * f2); }
#if defined(__SSE2__)
    // At of two offsets in SSE2 lanes: the same operations, so the same bits.
    __m128d At(__m128d xi) const {
      return _mm_add_pd(
          _mm_set1_pd(f0),
          _mm_mul_pd(xi, _mm_add_pd(_mm_set1_pd(f1), _mm_mul_pd(xi, _mm_set1_pd(f2)))));
    }
#endif
  };
  static AlongRow AlongAffine(const Affine2& f, double dy) { return {f[0] + f[2] * dy, f[1], 0}; }
  static AlongRow AlongQuadratic(const Quadratic2& f, double dy) {
    return {f[0] + f[2] * dy + f[5] * dy * dy, f[1] + f[4] * dy, f[3]};
  }
  struct TrianglePlan {
    bool usable = false;
    size_t count = 0;
    Eigen::Vector2d origin = Eigen::Vector2d::Zero();  // the first vertex
    Affine2 alpha{}, beta{};                           // plane parameter t = alpha / beta
    Quadratic2 e{};                                    // s beta (see PlaneTriangleRun)
    std::array<int, kMaxTriangleViews> views{};
    std::array<Affine2, kMaxTriangleViews> weight{};                   // interpolated weights
    std::array<std::array<Quadratic2, 3>, kMaxTriangleViews> pixel{};  // U, V, W per view
    std::array<const Block*, kMaxTriangleViews> images{};
    // Per view: its pixels per output pixel over the triangle (the larger
    // singular value of the affine map through the vertices' projections; 0 if
    // a vertex is behind the view), the footprint minification reads levels by.
    std::array<double, kMaxTriangleViews> footprint{};
    // Per view, with minification and a footprint over one pixel at the spans'
    // sample spacing: the mip levels its samples read (`mip` false: level 0).
    std::array<bool, kMaxTriangleViews> mip{};
    std::array<render::MipBlend, kMaxTriangleViews> blend{};
  };
  void PlanTriangle(const render::RaySpan& span, Pinned& pinned, TrianglePlan* out) const;
  // Select's views (ascending) and weights at a vertex ray, remembered over a
  // render (plane_vertices). The triangles around a vertex give its ray from
  // their own maps, equal up to rounding: Select runs on the ray rounded to
  // kVertexBits (VertexKey), which they share, so one Select serves them all.
  struct VertexViews {
    size_t count = 0;
    std::array<std::pair<int, double>, kMaxTriangleViews> views;
  };
  VertexViews ViewsAtVertex(const glc::Ray& ray, Pinned& pinned) const;
  mutable VertexTable<VertexViews> plane_vertices;
  // k > 1: the samples of a span without a usable plan (see plane_spans.cc).
  void PlaneGridSpan(const render::RaySpan& span, Pinned& pinned,
                     std::span<scene::RaySample> out) const;
  // A usable triangle's maps along one span's row (PlaneTriangleRun): the
  // plane parameter alpha / beta (a sample with |beta| <= beta_min misses the
  // plane), e = s beta, in xi = x - origin_x.
  struct PlaneRow {
    AlongRow alpha, beta, e;
    double beta_min, origin_x;
  };
  // One view of it: its pixel (u / w, v / w), weight, image (and mip levels
  // where the footprint is over one pixel; else null).
  struct PlaneViewRow {
    AlongRow u, v, w, weight;
    double x_max, y_max;
    const uint8_t* rgb;
    int width, height;
    const render::MipBlend* mip;
  };
  static void PlaneRunPass(std::span<const render::RaySpan> spans, const PlaneRow* rows,
                           const PlaneViewRow* views, const size_t* first_view,
                           const size_t* first_sample, size_t stride, double* xi, uint8_t* seen,
                           double* px, double* py, double* weight);
  // The samples of consecutive spans of one sub-row whose triangles have usable
  // plans (plans[s] of spans[s]): into out (the spans' samples in order), or
  // with rgba (one row per span) as SampleSpansRgba writes them (out not used).
  // With rgba, what it writes is counted into *tally.
  void PlaneTriangleRun(std::span<const render::RaySpan> spans,
                        std::span<const TrianglePlan* const> plans, Pinned& pinned,
                        std::span<scene::RaySample> out, std::span<float* const> rgba,
                        RowTally* tally) const;
  // SampleSpans with the plane proxy (out), and SampleSpansRgba's (rgba not
  // empty: out holds the answers of the spans that are not written directly).
  // Returns FinishRgba's result with rgba (else true).
  bool PlaneSpans(std::span<const render::RaySpan> spans, Pinned& pinned,
                  std::span<scene::RaySample> out, std::span<float* const> rgba) const;

  // --- The depth-map proxy along SampleSpans' runs (depth_spans.cc) ---

  // The samples of `spans` (one SampleSpans call's, in order) with the depth maps.
  // With rgba (SampleSpansRgba's rows), a one-view bilinear triangle's span is
  // written straight to its row and written[s] set; the others go to out.
  void DepthSpans(std::span<const render::RaySpan> spans, Pinned& pinned,
                  std::span<scene::RaySample> out, FallbackCounts& fallbacks,
                  std::span<float* const> rgba = {}, std::span<uint8_t> written = {}) const;

  // Select's views (ascending), weights and hits at a vertex ray, remembered
  // over a render (depth_vertices); count 0 unless a surface was hit.
  struct DepthVertex {
    size_t count = 0;
    std::array<int, kMaxTriangleViews> views{};
    std::array<double, kMaxTriangleViews> weight{}, t{};
  };
  DepthVertex DepthAtVertex(const glc::Ray& ray, Pinned& pinned) const;
  // (Keyed by the rounded ray: origin xyz, direction xyz, see DepthAtVertex.)
  mutable VertexTable<DepthVertex> depth_vertices;
  // A world plane over a triangle's rays: ray parameter alpha / beta, e = s beta,
  // and the view's homogeneous pixel (U, V, W) of the crossing.
  struct DepthPlaneMaps {
    Affine2 alpha{}, beta{};
    Quadratic2 e{};
    std::array<Quadratic2, 3> pixel{};
  };
  static DepthPlaneMaps MapsOfPlane(const render::RaySpan& span, const Eigen::Vector3d& q0,
                                    const Eigen::Vector3d& n, double c, const ViewGeometry& g);
  // Those maps along an output row (AlongRow).
  struct RowMaps {
    AlongRow alpha, beta, e, u, v, w;
  };
  // DepthTriangleSpan's first pass over `padded` samples (a multiple of 4) at
  // offsets xi along the row, four at a time (AVX lanes where the CPU has them,
  // else SSE2 pairs: the same operations as one sample at a time, so the same
  // bits). PlaneCrossings: a view's plane, the crossing t = alpha / beta, its
  // pixel (u / w, v / w as u (1 / w), v (1 / w)) and `front`: t > 0, w e > 0 and
  // the pixel in `box` (x0, y0, x1, y1, inclusive). AnchorCrossings: those, and
  // the anchor's march starts (t_start, their pixel as u / w, v / w) and `ok`:
  // 0 < t_start < t, beta > 0, w e > 0 and the pixel in `box`.
  static void PlaneCrossings(const RowMaps& m, const double* xi, size_t padded,
                             const std::array<double, 4>& box, double* t, double* px, double* py,
                             uint8_t* front);
  static void AnchorCrossings(const RowMaps& m, const RowMaps& start, const double* xi,
                              size_t padded, const std::array<double, 4>& box, double* t,
                              double* px, double* py, uint8_t* front, double* t_start, double* sx,
                              double* sy, uint8_t* ok);
  // AnchorCrossings' t and pixel where front and ok both hold (hit: 1), else
  // pixel -1 (hit: 0); the same bits.
  static void AnchorHits(const RowMaps& m, const RowMaps& start, const double* xi, size_t padded,
                         const std::array<double, 4>& box, double* t, double* hx, double* hy,
                         uint8_t* hit);
  // Per sample of AnchorCrossings' hit pixels (px, py) and march starts (sx,
  // sy) in a view's depth map of `width` x `height`, four at a time: the cell
  // (x, y) of taps that SurfaceDepth reads both points from, as
  // 64 (y - taps[1]) + x - taps[0], where they are at most `point` apart
  // (|dx| + |dy|), read from one cell, and that cell is within 64 of taps'
  // first in x and y; else -1 (TapRange's cells).
  static void PointCells(const double* px, const double* py, const double* sx, const double* sy,
                         size_t padded, int width, int height, const std::array<int, 4>& taps,
                         double point, int32_t* cell);
  // Views of a depth triangle plan, at most (more: Select per sample).
  static constexpr size_t kMaxDepthViews = 4;
  // One blended view of a depth triangle plan.
  struct DepthTriangleView {
    Affine2 weight{};                 // interpolated
    const Block* image = nullptr;     // colour
    const Block* depth = nullptr;     // depth map
    double t_guess = 0;               // the vertices' mean hit
    bool plane = false;               // a plane through the three hits: maps, surface
    DepthPlaneMaps maps;              // of that plane
    std::array<double, 3> surface{};  // its inverse depth a x + b y + e in view pixels
    std::array<std::array<Eigen::Vector3d, 3>, 2> start_hit;  // hits, march starts (world)
    // The hits' projections (the anchor's: and its march starts), with a margin,
    // in the image: `box` (x0, y0, x1, y1, view pixels); the taps SurfaceDepth
    // reads there, `taps` (x0, y0, x1, y1, at most 64 a side), with bit x - x0 of
    // mask[y - y0] set where the tap lies on the plane (boxed: all do).
    bool masked = false, boxed = false;
    std::array<double, 4> box{};
    std::array<int, 4> taps{};
    std::array<uint64_t, 64> mask;  // (rows 0 .. taps[3] - taps[1] set)
    // The anchor, masked and not boxed: bit x - x0 of cells[y - y0] set where
    // SurfaceDepth interpolates the cell of taps (x, y) .. (x + 1, y + 1)
    // (InterpolatedCells; rows 0 .. taps[3] - taps[1] - 1 set; none if the box
    // is not inside the map), and past_start: the plane's depth exceeds the
    // march start's (0.99 depth_min) everywhere in the box.
    std::array<uint64_t, 64> cells;
    bool past_start = false;
  };
  struct DepthTrianglePlan {
    bool usable = false;
    size_t count = 0;
    int anchor = -1;  // the view that shows the hit is the ray's first (depth_spans.cc)
    Eigen::Vector2d origin = Eigen::Vector2d::Zero();  // the first vertex
    std::array<int, kMaxDepthViews> views{};
    std::array<DepthTriangleView, kMaxDepthViews> view;
    DepthPlaneMaps start;  // the anchor's march starts (its plane z = 0.99 depth_min)
  };
  // The plan of a span's triangle, into `plan` (storage reused from plan to plan).
  void PlanDepthTriangle(const render::RaySpan& span, Pinned& pinned,
                         DepthTrianglePlan& plan) const;
  // (rgba: the span's row of SampleSpansRgba; false if the span's samples went to out.)
  bool DepthTriangleSpan(const render::RaySpan& span, const DepthTrianglePlan& plan, Pinned& pinned,
                         std::span<scene::RaySample> out, FallbackCounts& fallbacks,
                         float* rgba = nullptr) const;
  // The hit of `ray` in one view by the depth map's local plane (depth_spans.cc).
  bool LocalDepthHit(const glc::Ray& ray, int view_index, const Block& depth, double t_guess,
                     bool segment, double* t_hit, Eigen::Vector2d* pixel_hit) const;
};

}  // namespace rayspace::lightfield

// The plane proxy along the tiler's scanline runs (LightField::SampleSpans):
// the views of a mesh triangle chosen once from its three vertex rays
// (PlanTriangle, PlaneTriangleRun; with SampleSpansRgba one view's samples go
// straight into the output row), anchors every 16 pixels with interpolated
// weights for k > 1 where no triangle plan serves (PlaneGridSpan), and for k = 1
// anchor rays whose angle bounds prove one view blended in between
// (PlaneSegment). Every shortcut falls back to Select for a sample it cannot
// answer (docs/lightfield.md, "Plane proxy").
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "base/error.h"
#include "glc/plane.h"
#include "lightfield/light_field_impl.h"
#include "render/copy_path.h"
#include "render/mip_pyramid.h"
#include "render/source_image.h"

namespace rayspace::lightfield {

#if defined(__SSE2__)
namespace {

// An opaque answer as SampleSpansRgba writes it: (r, g, b, 1), alpha 1 times
// each channel of `rgb` (its fourth lane ignored).
inline void StoreOpaque(__m128 rgb, float* rgba) {
  const __m128 rgb_lanes = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
  _mm_storeu_ps(rgba, _mm_or_ps(_mm_and_ps(rgb, rgb_lanes), _mm_set_ps(1, 0, 0, 0)));
}

}  // namespace
#endif

LightField::Impl::VertexViews LightField::Impl::ViewsAtVertex(const glc::Ray& ray_in,
                                                              Pinned& pinned) const {
  const std::array<double, 6> key = VertexKey(ray_in);
  return plane_vertices.Get(key, [&] {
    thread_local std::vector<Candidate> chosen;
    thread_local std::vector<double> weights;
    Select(RayOfVertexKey(key), pinned, chosen, weights);
    VertexViews entry;
    if (chosen.size() > kMaxTriangleViews) return entry;  // count 0: not planned
    entry.count = chosen.size();
    for (size_t j = 0; j < chosen.size(); ++j) entry.views[j] = {chosen[j].view, weights[j]};
    std::sort(entry.views.begin(), entry.views.begin() + entry.count);
    return entry;
  });
}

// A triangle's plan: Select at its three vertex rays. Usable if every vertex
// blends the same views (at most kMaxTriangleViews, none with lens distortion:
// the triangle's projection into the view is then the rational map below).
// Written over *out, an earlier plan (what it reads of a usable plan is set
// here: the first `count` views' entries).
void LightField::Impl::PlanTriangle(const render::RaySpan& span, Pinned& pinned,
                                    TrianglePlan* out) const {
  TrianglePlan& plan = *out;
  plan.usable = false;
  plan.count = 0;
  std::array<VertexViews, 3> vertex;
  for (int corner = 0; corner < 3; ++corner) {
    const Eigen::Vector3d q(span.corners(0, corner), span.corners(1, corner), 1.0);
    Eigen::Matrix<double, 6, 1> value = span.world_ray * q;
    if (span.denominator != Eigen::RowVector3d(0, 0, 1)) value /= span.denominator.dot(q);
    vertex[corner] = ViewsAtVertex({value.head<3>(), value.tail<3>()}, pinned);
    if (vertex[corner].count == 0) return;
  }
  // The views: those of the vertices (ascending). With k = 1 they must agree;
  // with k > 1 the triangle blends the union of their views, a view weighing 0
  // at a vertex that does not blend it: ULR's blending field is continuous (a
  // view's weight falls to 0 as it leaves a ray's k best), and interpolated
  // from the vertices as where they agree.
  for (int corner = 0; corner < 3; ++corner) {
    for (size_t j = 0; j < vertex[corner].count; ++j) {
      const size_t before = plan.count;
      if (!AddToViewUnion(vertex[corner].views[j].first, plan.views, &plan.count)) return;
      if (corner > 0 && options.views == 1 && plan.count != before) return;
    }
  }
  std::array<std::array<double, kMaxTriangleViews>, 3> vertex_weights{};
  for (int corner = 0; corner < 3; ++corner) {
    for (size_t j = 0, i = 0; j < plan.count; ++j) {
      const bool blended =
          i < vertex[corner].count && vertex[corner].views[i].first == plan.views[j];
      vertex_weights[corner][j] = blended ? vertex[corner].views[i++].second : 0.0;
    }
  }
  // A view that some vertex does not blend weighs at most kMaxEnteringWeight
  // at the others: where a heavier view leaves the k best inside the triangle
  // (the blend's dominant view changes) the field is far from linear, and
  // interpolating it blurs the seam (-0.28 dB in the demo's plane-proxy bands
  // without this bound; none with it).
  if (!EnteringViewsAreLight(vertex_weights, plan.count, kMaxEnteringWeight)) return;
  for (size_t j = 0; j < plan.count; ++j) {
    if (geometry[plan.views[j]].distorted) return;
  }
  // Barycentric coordinates = B (x, y, 1).
  Eigen::Matrix3d corners;
  corners.topRows<2>() = span.corners;
  corners.row(2).setOnes();
  const double det = corners.determinant();
  if (!(std::abs(det) > 1e-9)) return;
  const Eigen::Matrix3d barycentric = corners.inverse();
  plan.origin = span.corners.col(0);
  const Eigen::Vector3d q0(plan.origin.x(), plan.origin.y(), 1.0);
  // Affine functions of the offset from the first vertex.
  auto affine = [&](const Eigen::RowVector3d& f) { return AffineAt(f, q0); };
  auto add = [](const Quadratic2& f, const Quadratic2& g) {
    Quadratic2 sum;
    for (int c = 0; c < 6; ++c) sum[c] = f[c] + g[c];
    return sum;
  };
  for (size_t j = 0; j < plan.count; ++j) {
    const Eigen::RowVector3d at_corners(vertex_weights[0][j], vertex_weights[1][j],
                                        vertex_weights[2][j]);
    plan.weight[j] = affine(at_corners * barycentric);
    plan.images[j] = &cache.Get(pinned, 2 * plan.views[j]);
  }
  // With o(q) = O q / s(q), d(q) = D q / s(q) (s = denominator . q) and the
  // plane n . X = c: t = (a . q) / (b . q) with a = c denominator - n^T O and
  // b = n^T D, and (P - C) s (b . q) = (O q - C s)(b . q) + (a . q)(D q).
  const Eigen::Vector3d& n = options.plane.normal;
  const double c = n.dot(options.plane.point);
  const Eigen::Matrix3d o_map = span.world_ray.topRows<3>();
  const Eigen::Matrix3d d_map = span.world_ray.bottomRows<3>();
  plan.alpha = affine(c * span.denominator - n.transpose() * o_map);
  plan.beta = affine(n.transpose() * d_map);
  plan.e = Product(affine(span.denominator), plan.beta);
  for (size_t j = 0; j < plan.count; ++j) {
    const ViewGeometry& g = geometry[plan.views[j]];
    // The camera frame's (P - C) s (b . q), row by row, then K.
    const Eigen::Matrix3d relative = g.cam_from_world * (o_map - g.center * span.denominator);
    const Eigen::Matrix3d direction = g.cam_from_world * d_map;
    std::array<Quadratic2, 3> h;
    for (int r = 0; r < 3; ++r) {
      h[r] = add(Product(affine(relative.row(r)), plan.beta),
                 Product(plan.alpha, affine(direction.row(r))));
    }
    for (int k = 0; k < 6; ++k) {
      plan.pixel[j][0][k] = g.fx * h[0][k] + g.skew * h[1][k] + g.cx * h[2][k];
      plan.pixel[j][1][k] = g.fy * h[1][k] + g.cy * h[2][k];
      plan.pixel[j][2][k] = h[2][k];
    }
  }
  // Each view's footprint: the affine map through the three vertices' projections
  // (the rational map's secant, exact for an affine camera-to-plane map).
  Eigen::Matrix2d edges;  // output offsets of vertices 1 and 2 from vertex 0 (columns)
  edges << span.corners.col(1) - span.corners.col(0), span.corners.col(2) - span.corners.col(0);
  const Eigen::Matrix2d inverse_edges = edges.inverse();
  auto at = [](const Quadratic2& f, const Eigen::Vector2d& d) {
    return f[0] + f[1] * d.x() + f[2] * d.y() + f[3] * d.x() * d.x() + f[4] * d.x() * d.y() +
           f[5] * d.y() * d.y();
  };
  for (size_t j = 0; j < plan.count; ++j) {
    plan.footprint[j] = 0;
    plan.mip[j] = false;
    std::array<Eigen::Vector2d, 3> projected;
    bool in_front = true;
    for (int corner = 0; corner < 3; ++corner) {
      const Eigen::Vector2d d =
          corner == 0 ? Eigen::Vector2d::Zero() : Eigen::Vector2d(edges.col(corner - 1));
      const double w = at(plan.pixel[j][2], d);
      const double s = at(plan.e, d);
      in_front = in_front && w * s > 0;
      projected[corner] = Eigen::Vector2d(at(plan.pixel[j][0], d), at(plan.pixel[j][1], d)) / w;
    }
    if (!in_front) continue;
    Eigen::Matrix2d moved;
    moved << projected[1] - projected[0], projected[2] - projected[0];
    plan.footprint[j] = render::LargerSingularValue(moved * inverse_edges);
    // (Every span of a triangle has the same sample spacing.)
    const double level = render::MipLevelFor(plan.footprint[j] * span.step);
    if (options.minification == scene::Minification::kMip && level > 0) {
      plan.mip[j] = true;
      plan.blend[j] = render::BlendFor(*plan.images[j]->pyramid, level);
    }
  }
  plan.usable = true;
}

// The first pass of PlaneTriangleRun over the samples of its spans (span s's
// samples from first_sample[s], its maps rows[s] and its views
// views[first_view[s] .. first_view[s + 1])), four at a time (AVX lanes where
// the CPU has them, else SSE2 pairs: the same operations as one sample at a
// time, so the same bits): the offsets xi = (x + i step) - origin_x, each
// view's pixel (u (1 / w), v (1 / w)) into px, py + j stride (with several
// views: its weight into weight + j stride), and `seen`: the plane in front
// (t = alpha / beta > 0, see below), |beta| > beta_min and, for every view,
// w e > 0 and the pixel within half a pixel of the image. A span's last lanes
// write up to 3 entries past it (the next span's, written after).
RAYSPACE_AVX_CLONES void LightField::Impl::PlaneRunPass(
    std::span<const render::RaySpan> spans, const PlaneRow* rows, const PlaneViewRow* views,
    const size_t* first_view, const size_t* first_sample, size_t stride, double* xi, uint8_t* seen,
    double* px, double* py, double* weight) {
  for (size_t span = 0; span < spans.size(); ++span) {
    const PlaneRow& row = rows[span];
    const AlongRow &alpha = row.alpha, &beta = row.beta, &e = row.e;
    const double x = spans[span].x, step = spans[span].step;
    const size_t o = first_sample[span];
    const size_t view_count = first_view[span + 1] - first_view[span];
    const PlaneViewRow* maps = views + first_view[span];
    const size_t end = o + static_cast<size_t>(spans[span].count);
    Double4 at = {0.0, 1.0, 2.0, 3.0};  // sample indices along the span (exact)
    for (size_t i = o; i < end; i += 4, at += 4.0) {
      const Double4 offset = (x + at * step) - row.origin_x;
      // AlongRow::At: f0 + x (f1 + x f2).
      const Double4 a = alpha.f0 + offset * (alpha.f1 + offset * alpha.f2);
      const Double4 b = beta.f0 + offset * (beta.f1 + offset * beta.f2);
      const Double4 s = e.f0 + offset * (e.f1 + offset * e.f2);
      // t = a / b > 0 without the division: a and b of one sign, b finite and
      // |a| >= 2^-1000 |b| (so that t does not round to 0; a plane closer than
      // that to the ray's origin is left to Select).
      const Double4 abs_a = a < 0.0 ? -a : a, abs_b = b < 0.0 ? -b : b;
      const Mask4 in_front = (((a > 0.0) & (b > 0.0)) | ((a < 0.0) & (b < 0.0))) &
                             (abs_b < std::numeric_limits<double>::infinity()) &
                             (abs_a >= abs_b * 0x1p-1000);
      Mask4 shown = in_front & (abs_b > row.beta_min);
      for (size_t j = 0; j < view_count; ++j) {
        const PlaneViewRow& m = maps[j];
        const Double4 w = m.w.f0 + offset * (m.w.f1 + offset * m.w.f2);
        const Double4 inverse = 1.0 / w;
        const Double4 u = (m.u.f0 + offset * (m.u.f1 + offset * m.u.f2)) * inverse;
        const Double4 v = (m.v.f0 + offset * (m.v.f1 + offset * m.v.f2)) * inverse;
        shown &= (w * s > 0.0) & (u >= -0.5) & (v >= -0.5) & (u <= m.x_max) & (v <= m.y_max);
        std::memcpy(px + j * stride + i, &u, sizeof u);
        std::memcpy(py + j * stride + i, &v, sizeof v);
        if (view_count > 1) {
          const Double4 w_j = m.weight.f0 + offset * (m.weight.f1 + offset * m.weight.f2);
          std::memcpy(weight + j * stride + i, &w_j, sizeof w_j);
        }
      }
      std::memcpy(xi + i, &offset, sizeof offset);
      for (int k = 0; k < 4; ++k) seen[i + k] = static_cast<uint8_t>(shown[k] & 1);
    }
  }
}

// Spans of usable triangles, one after another along a sub-row: a view's pixel
// is a ratio of quadratics in the output pixel (PlanTriangle), evaluated per
// sample by Horner's rule in the offset from the triangle's first vertex
// (double precision; whatever sample a span starts at, so that tiles do not
// change the bits); the weights are the vertices' interpolated. A sample that a
// blended view does not see (or that misses the plane) gets Select. Pass 1
// (PlaneRunPass) fills arrays over the whole run; pass 2 reads the images:
// consecutive spans that one bilinear view, or the same several bilinear views,
// write straight into one row take CopyRow's kernel together.
void LightField::Impl::PlaneTriangleRun(std::span<const render::RaySpan> spans,
                                        std::span<const TrianglePlan* const> plans, Pinned& pinned,
                                        std::span<scene::RaySample> out,
                                        std::span<float* const> rgba, RowTally* tally) const {
  const size_t span_count = spans.size();
  thread_local std::vector<size_t> first_sample;  // per span, and the run's total
  thread_local std::vector<PlaneViewRow> view_rows;
  thread_local std::vector<size_t> first_view;  // per span: its views in view_rows
  thread_local std::vector<uint8_t> fast_of;    // per span: bilinear, no mip levels
  thread_local std::vector<PlaneRow> rows;      // per span
  first_sample.resize(span_count + 1);
  rows.resize(span_count);
  first_view.resize(span_count + 1);
  fast_of.resize(span_count);
  first_sample[0] = 0;
  size_t most_views = 0;
  for (size_t s = 0; s < span_count; ++s) {
    first_sample[s + 1] = first_sample[s] + static_cast<size_t>(spans[s].count);
    most_views = std::max(most_views, plans[s]->count);
  }
  const size_t total = first_sample[span_count];
  // Each span's pass writes up to 3 samples past its end (into the next span's,
  // which its own pass then writes); InteriorBilinearAt reads up to a multiple
  // of 4 entries.
  const size_t stride = (total + 7) & ~size_t{3};
  thread_local std::vector<double> xi_of, px_of, py_of, weight_of;
  thread_local std::vector<uint8_t> seen_of;
  auto grow = [](auto& v, size_t size) {
    if (v.size() < size) v.resize(size);
  };
  grow(xi_of, stride);
  grow(seen_of, stride);
  grow(px_of, stride * most_views);
  grow(py_of, stride * most_views);
  if (most_views > 1) grow(weight_of, stride * most_views);
  double* xi = xi_of.data();
  uint8_t* seen = seen_of.data();
  const bool bilinear = options.interpolation == scene::Interpolation::kBilinear;
  view_rows.clear();
  for (size_t s = 0; s < span_count; ++s) {
    const render::RaySpan& span = spans[s];
    const TrianglePlan& plan = *plans[s];
    // Along the span's row, in xi = x - (the first vertex's x): affine f0 + f1
    // xi, quadratic f0 + xi (f1 + xi f2).
    const double dy = span.y - plan.origin.y();
    PlaneRow& row = rows[s];
    row.alpha = AlongAffine(plan.alpha, dy);
    row.beta = AlongAffine(plan.beta, dy);
    row.e = AlongQuadratic(plan.e, dy);
    row.beta_min = 1e-9 * std::abs(row.beta.f0);
    row.origin_x = plan.origin.x();
    first_view[s] = view_rows.size();
    bool fast = bilinear;  // see pass 2
    for (size_t j = 0; j < plan.count; ++j) {
      const ViewGeometry& g = geometry[plan.views[j]];
      const Block& image = *plan.images[j];
      view_rows.push_back({AlongQuadratic(plan.pixel[j][0], dy),
                           AlongQuadratic(plan.pixel[j][1], dy),
                           AlongQuadratic(plan.pixel[j][2], dy),
                           plan.count == 1 ? AlongRow{1, 0, 0} : AlongAffine(plan.weight[j], dy),
                           g.width - 0.5, g.height - 0.5, image.rgb.data(), image.width,
                           image.height, plan.mip[j] ? &plan.blend[j] : nullptr});
      fast = fast && !plan.mip[j];
    }
    fast_of[s] = fast;
  }
  first_view[span_count] = view_rows.size();
  PlaneRunPass(spans, rows.data(), view_rows.data(), first_view.data(), first_sample.data(), stride,
               xi, seen, px_of.data(), py_of.data(), most_views > 1 ? weight_of.data() : nullptr);

  // Pass 2. A sample some view does not see gets Select. Bilinear without mip
  // levels, where a view's four taps are inside its image: AddBilinearRgb8's
  // SSE2 arithmetic with the sum kept in a register (the same bits); otherwise
  // the view's kernel through AddSampleMip / AddSampleRgb8. Sample i of the run
  // (of span s) into out[i], or as SampleSpansRgba's RGBA into rgba[s].
  thread_local std::vector<Candidate> chosen;
  thread_local std::vector<double> weights;
  auto answer = [&](size_t s, size_t i, const scene::RaySample& sample) {
    if (!rgba.empty()) {
      render::RaySpanSource::WriteRgba(sample, rgba[s] + 4 * (i - first_sample[s]));
      tally->unseen += sample.alpha == 0;
      tally->translucent += sample.alpha != 1.0f;
    } else {
      out[i] = sample;
    }
  };
  auto sample_at = [&](size_t s, size_t i) {
    if (!seen[i]) {
      Select(spans[s].Ray(static_cast<int>(i - first_sample[s])), pinned, chosen, weights);
      answer(s, i, Blend(pinned, chosen, weights));
      return;
    }
    const PlaneViewRow* maps = view_rows.data() + first_view[s];
    const size_t m_count = first_view[s + 1] - first_view[s];
    // The plane parameter (AlongRow::At as in PlaneRunPass).
    const double t = rows[s].alpha.At(xi[i]) / rows[s].beta.At(xi[i]);
    double depth = 0;
#if defined(__SSE2__)
    if (fast_of[s]) {
      __m128 sum = _mm_setzero_ps();
      size_t j = 0;
      for (; j < m_count; ++j) {
        const PlaneViewRow& m = maps[j];
        __m128 value;
        if (!InteriorBilinear(m.rgb, m.width, m.height, px_of[j * stride + i],
                              py_of[j * stride + i], &value)) {
          break;
        }
        const double weight = m.weight.At(xi[i]);
        sum = _mm_add_ps(sum, _mm_mul_ps(_mm_set1_ps(static_cast<float>(weight)), value));
        depth += weight * t;
      }
      if (j == m_count) {
        const __m128 clamped = _mm_min_ps(_mm_max_ps(sum, _mm_setzero_ps()), _mm_set1_ps(1.0f));
        if (!rgba.empty()) {
          StoreOpaque(clamped, rgba[s] + 4 * (i - first_sample[s]));
          return;
        }
        alignas(16) float rgb[4];
        _mm_store_ps(rgb, clamped);
        scene::RaySample& sample = out[i];
        sample.rgb = Eigen::Vector3f(rgb[0], rgb[1], rgb[2]);
        sample.alpha = 1;
        sample.depth = static_cast<float>(depth);
        return;
      }
      depth = 0;  // a view's taps reach the border: all views again, below
    }
#endif
    alignas(16) float rgb[4] = {0, 0, 0, 0};
    for (size_t j = 0; j < m_count; ++j) {
      const PlaneViewRow& m = maps[j];
      const double px = px_of[j * stride + i], py = py_of[j * stride + i];
      const double weight = m.weight.At(xi[i]);
      if (m.mip != nullptr) {
        render::AddSampleMip(options.interpolation, *m.mip, px, py, static_cast<float>(weight),
                             rgb);
      } else {
        render::AddSampleRgb8(options.interpolation, m.rgb, m.width, m.height, px, py,
                              static_cast<float>(weight), rgb);
      }
      depth += weight * t;
    }
    scene::RaySample sample;
    sample.rgb = Eigen::Vector3f(rgb[0], rgb[1], rgb[2]).cwiseMax(0.0f).cwiseMin(1.0f);
    sample.alpha = 1;
    sample.depth = static_cast<float>(depth);
    answer(s, i, sample);
  };
  // One bilinear view written straight to the row: CopyRow's kernel over the
  // pixels of consecutive such spans of one view and one row (the same bits as
  // sample_at), clamped as sample_at clamps; the samples it leaves and those the
  // view does not see through sample_at.
  auto one_view_row = [&](size_t s) {
    return !rgba.empty() && fast_of[s] && first_view[s + 1] - first_view[s] == 1;
  };
#if defined(__SSE2__)
  // Several bilinear views written straight to consecutive pixels of one row,
  // spans [s, last) blending the same views: each view's colours by CopyRow's
  // kernel (the InteriorBilinear colours of sample_at), then per sample
  // sample_at's weighted sum in the same order, clamped, alpha 1; the samples
  // some view's kernel leaves, and those not seen, through sample_at.
  auto blended_rows = [&](size_t s, size_t last) {
    const PlaneViewRow* maps = view_rows.data() + first_view[s];
    const size_t m_count = first_view[s + 1] - first_view[s];
    const size_t o = first_sample[s], n = first_sample[last] - o;
    alignas(16) cv::Vec4f colour[kMaxTriangleViews][render::kBilinearAtMax];
    size_t owner = s;  // the span of sample i (ascending)
    for (size_t begin = 0; begin < n; begin += render::kBilinearAtMax) {
      const int count = static_cast<int>(std::min<size_t>(render::kBilinearAtMax, n - begin));
      uint32_t others = 0;
      for (size_t j = 0; j < m_count; ++j) {
        const PlaneViewRow& m = maps[j];
        others |= render::InteriorBilinearAt(
            m.rgb, m.width, m.height, px_of.data() + j * stride + o + begin,
            py_of.data() + j * stride + o + begin, count, colour[j]);
      }
      float* row = rgba[s] + 4 * begin;
      for (int k = 0; k < count; ++k) {
        const size_t i = o + begin + k;
        while (first_sample[owner + 1] <= i) ++owner;
        if (((others >> k) & 1) != 0 || !seen[i]) {
          sample_at(owner, i);
          continue;
        }
        __m128 sum = _mm_setzero_ps();
        for (size_t j = 0; j < m_count; ++j) {
          const float weight = static_cast<float>(weight_of[j * stride + i]);
          sum = _mm_add_ps(sum, _mm_mul_ps(_mm_set1_ps(weight), _mm_load_ps(&colour[j][k][0])));
        }
        StoreOpaque(_mm_min_ps(_mm_max_ps(sum, _mm_setzero_ps()), _mm_set1_ps(1.0f)), row + 4 * k);
      }
    }
  };
  // Whether span b continues span a's row with the same bilinear views.
  auto same_blend = [&](size_t a, size_t b) {
    const size_t m_count = first_view[a + 1] - first_view[a];
    if (!fast_of[b] || first_view[b + 1] - first_view[b] != m_count ||
        rgba[b] != rgba[a] + 4 * spans[a].count) {
      return false;
    }
    for (size_t j = 0; j < m_count; ++j) {
      if (view_rows[first_view[a] + j].rgb != view_rows[first_view[b] + j].rgb) return false;
    }
    return true;
  };
#endif
  for (size_t s = 0, last; s < span_count; s = last) {
    last = s + 1;
    if (!one_view_row(s)) {
#if defined(__SSE2__)
      if (!rgba.empty() && fast_of[s]) {
        while (last < span_count && same_blend(last - 1, last)) ++last;
        blended_rows(s, last);
        continue;
      }
#endif
      for (size_t i = first_sample[s]; i < first_sample[s + 1]; ++i) sample_at(s, i);
      continue;
    }
    const PlaneViewRow& m = view_rows[first_view[s]];
    while (last < span_count && one_view_row(last) && view_rows[first_view[last]].rgb == m.rgb &&
           rgba[last] == rgba[last - 1] + 4 * spans[last - 1].count) {
      ++last;
    }
    size_t owner = s;  // the span of the sample `other` is given (ascending)
    auto other = [&](size_t k) {
      const size_t i = first_sample[s] + k;
      while (first_sample[owner + 1] <= i) ++owner;
      sample_at(owner, i);
    };
    const size_t o = first_sample[s];
    BilinearIntoRow(m.rgb, m.width, m.height, px_of.data() + o, py_of.data() + o, seen + o,
                    first_sample[last] - o, reinterpret_cast<cv::Vec4f*>(rgba[s]), other);
  }
}

bool LightField::Impl::PlaneSpans(std::span<const render::RaySpan> spans, Pinned& pinned,
                                  std::span<scene::RaySample> out,
                                  std::span<float* const> rgba) const {
  const bool direct = !rgba.empty();
  thread_local Segment segment;
  // The plans of the triangles met in this call (ids name triangles within it).
  // (plans[0, plan_triangle.size()) are this call's; the others are kept to be
  // written over: a plan is large.)
  thread_local std::vector<TrianglePlan> plans;
  thread_local std::vector<int> plan_triangle;  // plans[i] is of triangle plan_triangle[i]
  thread_local std::vector<uint8_t> written;    // direct: span s written to rgba[s]
  RowTally tally;                               // of the written spans
  plan_triangle.clear();
  written.assign(spans.size(), 0);
  size_t offset = 0;
  for (size_t first = 0, last; first < spans.size(); first = last) {
    // A segment: spans that continue one another along one sub-row.
    size_t count = spans[first].count;
    for (last = first + 1; last < spans.size(); ++last) {
      const render::RaySpan& previous = spans[last - 1];
      const render::RaySpan& next = spans[last];
      if (next.y != previous.y || next.step != previous.step ||
          std::abs(next.x - (previous.x + previous.count * previous.step)) > 1e-9 * next.step) {
        break;
      }
      count += next.count;
    }
    RAYSPACE_CHECK(offset + count <= out.size(), "spans overrun " << out.size() << " samples");
    const std::span<scene::RaySample> segment_out = out.subspan(offset, count);
    offset += count;
    // Spans of triangles whose vertices agree on their views (k = 1; any with
    // k > 1) take the triangle's plan; runs of the others PlaneSegment (k = 1)
    // or PlaneGridSpan.
    segment.rays.clear();
    segment.x.clear();
    size_t done = 0, pending_begin = 0;
    auto flush = [&] {
      if (segment.rays.empty()) return;
      PlaneSegment(segment, pinned, segment_out.subspan(pending_begin, segment.rays.size()));
      segment.rays.clear();
      segment.x.clear();
    };
    // Consecutive spans of usable triangles: spans [run_first, s) of the
    // segment, from sample run_begin, with their plans (indices into plans).
    thread_local std::vector<size_t> run_plan;
    thread_local std::vector<const TrianglePlan*> run_plans;
    size_t run_first = first, run_begin = 0;
    run_plan.clear();
    auto flush_run = [&](size_t s) {
      if (run_plan.empty()) return;
      run_plans.clear();
      for (size_t index : run_plan) run_plans.push_back(&plans[index]);
      PlaneTriangleRun(spans.subspan(run_first, s - run_first), run_plans, pinned,
                       segment_out.subspan(run_begin, done - run_begin),
                       direct ? rgba.subspan(run_first, s - run_first) : std::span<float* const>{},
                       &tally);
      std::fill(written.begin() + run_first, written.begin() + s, direct);
      run_plan.clear();
    };
    for (size_t s = first; s < last; ++s) {
      const render::RaySpan& span = spans[s];
      size_t index = 0;  // its plan is plans[index - 1]; 0: none
      if (span.triangle >= 0) {
        // (Recent triangles first: a tile row meets a few triangles in turn.)
        index = plan_triangle.size();
        while (index > 0 && plan_triangle[index - 1] != span.triangle) --index;
        if (index == 0) {
          if (plans.size() == plan_triangle.size()) plans.emplace_back();
          PlanTriangle(span, pinned, &plans[plan_triangle.size()]);
          plan_triangle.push_back(span.triangle);
          index = plan_triangle.size();
        }
      }
      if (index > 0 && plans[index - 1].usable) {
        flush();
        if (run_plan.empty()) {
          run_first = s;
          run_begin = done;
        }
        run_plan.push_back(index - 1);
        done += span.count;
        continue;
      }
      flush_run(s);
      const std::span<scene::RaySample> span_out = segment_out.subspan(done, span.count);
      if (options.views > 1) {
        PlaneGridSpan(span, pinned, span_out);
      } else {
        if (segment.rays.empty()) pending_begin = done;
        for (int i = 0; i < span.count; ++i) {
          segment.rays.push_back(span.Ray(i));
          segment.x.push_back(span.x + i * span.step);
        }
      }
      done += span.count;
    }
    flush();
    flush_run(last);
  }
  RAYSPACE_CHECK(offset == out.size(),
                 "spans hold " << offset << " of " << out.size() << " samples");
  if (direct) return FinishRgba(spans, out, rgba, written, FallbackCounts{}, &tally);
  CountBatch(out, FallbackCounts{});
  return true;
}

// k > 1, a span without a usable triangle plan: anchors at the multiples of 16
// of x on the span's row, selected in full with the span's map (so that they do
// not depend on where tiles or other triangles cut the row). A sample between
// two anchors that blend the same views blends those at its exact projections,
// with the anchors' weights interpolated linearly in x; the others get Select.
void LightField::Impl::PlaneGridSpan(const render::RaySpan& span, Pinned& pinned,
                                     std::span<scene::RaySample> out) const {
  constexpr double kGrid = 16;
  const double x_last = span.x + (span.count - 1) * span.step;
  const double first = std::floor(span.x / kGrid);
  const int anchors = std::max(2, static_cast<int>(std::ceil(x_last / kGrid) - first) + 1);
  thread_local std::vector<VertexViews> at;
  at.resize(anchors);
  const bool weighted = span.denominator != Eigen::RowVector3d(0, 0, 1);
  for (int a = 0; a < anchors; ++a) {
    const Eigen::Vector3d q((first + a) * kGrid, span.y, 1.0);
    Eigen::Matrix<double, 6, 1> value = span.world_ray * q;
    if (weighted) value /= span.denominator.dot(q);
    at[a] = ViewsAtVertex({value.head<3>(), value.tail<3>()}, pinned);
  }
  thread_local std::vector<Candidate> chosen;
  thread_local std::vector<double> weights;
  for (int i = 0; i < span.count; ++i) {
    const double x = span.x + i * span.step;
    const int a = std::clamp(static_cast<int>(std::floor(x / kGrid) - first), 0, anchors - 2);
    const VertexViews& left = at[a];
    const VertexViews& right = at[a + 1];
    bool same = left.count > 0 && left.count == right.count;
    for (size_t j = 0; j < left.count && same; ++j) {
      same = left.views[j].first == right.views[j].first;
    }
    const glc::Ray ray = span.Ray(i);
    const Eigen::Vector3d& d = ray.direction;
    const double t = glc::PlaneRayParameter(options.plane, ray.origin, d);
    same = same && t > 0 && d.allFinite() && ray.origin.allFinite();
    const double lambda = (x - (first + a) * kGrid) / kGrid;
    alignas(16) float rgb[4] = {0, 0, 0, 0};
    double depth = 0;
    const Eigen::Vector3d p = ray.origin + t * d;
    for (size_t j = 0; j < left.count && same; ++j) {
      const ViewGeometry& g = geometry[left.views[j].first];
      const Eigen::Vector3d pc = g.cam_from_world * (p - g.center);
      if (!(pc.z() > 0)) {
        same = false;
        break;
      }
      const Eigen::Vector2d px = CamToPixel(g, pc);
      same = InsideImage(g, px);
      if (!same) break;
      const double weight = (1 - lambda) * left.views[j].second + lambda * right.views[j].second;
      const Block& image = cache.Get(pinned, 2 * left.views[j].first);
      render::AddSampleRgb8(options.interpolation, image.rgb.data(), image.width, image.height,
                            px.x(), px.y(), static_cast<float>(weight), rgb);
      depth += weight * t;
    }
    scene::RaySample& sample = out[i];
    if (!same) {
      Select(ray, pinned, chosen, weights);
      sample = Blend(pinned, chosen, weights);
      continue;
    }
    sample.rgb = Eigen::Vector3f(rgb[0], rgb[1], rgb[2]).cwiseMax(0.0f).cwiseMin(1.0f);
    sample.alpha = 1;
    sample.depth = static_cast<float>(depth);
  }
}

// The plane proxy along a segment of coherent rays (one sub-row of the tiler),
// k = 1. A ray blends the smallest angle theta_v = angle(d, P - C_v) among its
// candidate views that see P. Between two rays a and
// b of the segment each theta_v changes by at most the angle the ray direction
// turns (at most the sum of the chords between consecutive unit directions,
// times 1.001) plus the angle the plane points sweep as seen from C_v (at most
// their path length over their distance to C_v, times 1.01). If these bounds, from a and b,
// separate the same view from all others, every ray in between blends exactly it: only it
// is projected, with Select's very expressions — the same bits as Select. Anchor rays (a, b)
// are at most 16 pixels apart; where the bounds do not separate, the block is
// halved down to 4 rays, then its rays get Select.
void LightField::Impl::PlaneSegment(const Segment& segment, Pinned& pinned,
                                    std::span<scene::RaySample> out) const {
  const std::vector<glc::Ray>& rays = segment.rays;
  const int n = static_cast<int>(rays.size());
  thread_local std::vector<Candidate> chosen, ranked;
  thread_local std::vector<double> weights;
  thread_local std::vector<Eigen::Vector3d> points;
  thread_local std::vector<double> plane_t;
  thread_local std::vector<int> lists;         // candidate list id, or kNoPlane
  thread_local std::vector<int> anchor_first;  // per ray: its views in anchor_views, or -1
  // Prefix sums over the segment: path length of the plane points, bound on the
  // turn of the ray direction, rays without a plane point.
  thread_local std::vector<double> path_prefix, turn_prefix;
  thread_local std::vector<int> invalid_prefix;
  thread_local std::vector<Eigen::Vector3d> unit;
  struct AnchorView {
    int view;
    double angle;
    bool sees;
    Eigen::Vector2d pixel;
  };
  thread_local std::vector<AnchorView> anchor_views;
  constexpr int kNoPlane = -3;
  points.resize(n);
  plane_t.resize(n);
  lists.resize(n);
  unit.resize(n);
  path_prefix.resize(n);
  turn_prefix.resize(n);
  invalid_prefix.resize(n + 1);
  anchor_first.assign(n, -1);
  anchor_views.clear();
  invalid_prefix[0] = 0;
  for (int i = 0; i < n; ++i) {
    const glc::Ray& ray = rays[i];
    const Eigen::Vector3d& d = ray.direction;
    // Select's expressions.
    const double t = glc::PlaneRayParameter(options.plane, ray.origin, d);
    plane_t[i] = t;
    points[i] = ray.origin + t * d;
    lists[i] = kNoPlane;
    if (d.squaredNorm() > 0 && d.allFinite() && ray.origin.allFinite() && t > 0) {
      lists[i] = footprints.CandidateId(t, points[i]);  // Candidates(ray), without recomputing t
      unit[i] = d.normalized();
    }
    invalid_prefix[i + 1] = invalid_prefix[i] + (lists[i] == kNoPlane ? 1 : 0);
    path_prefix[i] = turn_prefix[i] = 0;
    if (i > 0 && lists[i] != kNoPlane && lists[i - 1] != kNoPlane) {
      path_prefix[i] = path_prefix[i - 1] + (points[i] - points[i - 1]).norm();
      // The angle between unit vectors with chord c is 2 asin(c / 2) <=
      // 1.001 c for c <= 0.1.
      const double chord = (unit[i] - unit[i - 1]).norm();
      turn_prefix[i] = turn_prefix[i - 1] +
                       (chord <= 0.1 ? 1.001 * chord : std::numeric_limits<double>::infinity());
    }
  }
  auto full = [&](int i) {
    Select(rays[i], pinned, chosen, weights);
    out[i] = Blend(pinned, chosen, weights);
  };
  // An anchor: its candidates' angles and visibility (Select's plane branch,
  // kept), and its sample.
  auto anchor = [&](int i) {
    if (lists[i] == kNoPlane) {
      out[i] = scene::RaySample{};  // what Select gives: no view
      return;
    }
    anchor_first[i] = static_cast<int>(anchor_views.size());
    ranked.clear();
    for (int v : footprints.CandidateList(lists[i])) {
      const ViewGeometry& g = geometry[v];
      const Eigen::Vector3d pc = g.cam_from_world * (points[i] - g.center);
      AnchorView view{v, AngleBetween(rays[i].direction, points[i] - g.center), false,
                      Eigen::Vector2d::Zero()};
      if (pc.z() > 0) {
        view.pixel = CamToPixel(g, pc);
        view.sees = InsideImage(g, view.pixel);
      }
      anchor_views.push_back(view);
      if (view.sees) ranked.push_back({v, view.angle, plane_t[i], view.pixel});
    }
    Weigh(ranked, chosen, weights);
    out[i] = Blend(pinned, chosen, weights);
  };
  // The views of both anchors' candidate lists with their angles and visibility
  // at both.
  struct EndView {
    int view;
    double angle[2];
    bool sees[2];
  };
  thread_local std::vector<EndView> ends;
  auto end_views = [&](int a, int b) {
    ends.clear();
    const std::span<const int> la = footprints.CandidateList(lists[a]),
                               lb = footprints.CandidateList(lists[b]);
    size_t i = 0, j = 0;
    while (i < la.size() || j < lb.size()) {
      const int va = i < la.size() ? la[i] : std::numeric_limits<int>::max();
      const int vb = j < lb.size() ? lb[j] : std::numeric_limits<int>::max();
      const int v = std::min(va, vb);
      EndView e{v, {0, 0}, {false, false}};
      for (int side = 0; side < 2; ++side) {
        const bool listed = side == 0 ? va == v : vb == v;
        const int r = side == 0 ? a : b;
        if (listed) {
          const AnchorView& view = anchor_views[anchor_first[r] + (side == 0 ? i : j)];
          e.angle[side] = view.angle;
          e.sees[side] = view.sees;
        } else {
          e.angle[side] = AngleBetween(rays[r].direction, points[r] - geometry[v].center);
        }
      }
      if (va == v) ++i;
      if (vb == v) ++j;
      ends.push_back(e);
    }
  };
  // k = 1: the view blended all along (a, b); false if the bounds do not show it.
  std::array<int, 1> best{};
  auto separate = [&](int a, int b) {
    if (invalid_prefix[b + 1] != invalid_prefix[a]) return false;
    end_views(a, b);
    std::array<int, 2> top{};
    for (int side = 0; side < 2; ++side) {
      double smallest = std::numeric_limits<double>::infinity();
      int view = -1;
      for (const EndView& e : ends) {  // ascending views: ties go to the lower one, as in Weigh
        if (e.sees[side] && e.angle[side] < smallest) {
          smallest = e.angle[side];
          view = e.view;
        }
      }
      if (view < 0) return false;
      top[side] = view;
    }
    if (top[0] != top[1]) return false;
    best[0] = top[0];
    const double path = path_prefix[b] - path_prefix[a];
    const double turn = turn_prefix[b] - turn_prefix[a];
    if (!std::isfinite(turn) || !std::isfinite(path)) return false;
    double best_upper = -std::numeric_limits<double>::infinity();
    double rest_lower = std::numeric_limits<double>::infinity();
    for (const EndView& e : ends) {
      const Eigen::Vector3d& c = geometry[e.view].center;
      const double r = std::min((points[a] - c).norm(), (points[b] - c).norm()) - path;
      if (!(r > 0) || path > 0.1 * r) return false;
      // 1.01: a chord of length l at distance >= r subtends at most
      // 2 asin(l / 2r) <= 1.01 l / r for l / r <= 0.1. Plus rounding.
      const double sweep = turn * (1 + 1e-9) + 1.01 * path / r + 1e-12;
      // (The directions turn at most `turn` between a and b; the angle a view
      // sees the plane points sweep is at most the second term.)
      const double sum = e.angle[0] + e.angle[1];
      if (e.view == best[0]) {
        best_upper = std::max(best_upper, 0.5 * (sum + sweep));
      } else {
        rest_lower = std::min(rest_lower, 0.5 * (sum - sweep));
      }
    }
    return rest_lower > best_upper;
  };
  // The projection of plane point p into view g, Select's expressions; false if
  // the view does not see it.
  auto project = [&](const ViewGeometry& g, const Eigen::Vector3d& p, Eigen::Vector2d* px) {
    const Eigen::Vector3d pc = g.cam_from_world * (p - g.center);
    if (!(pc.z() > 0)) return false;
    *px = CamToPixel(g, pc);
    return InsideImage(g, *px);
  };
  // k = 1: the rays strictly between two anchors, given the separation: the one
  // view has weight 1 whatever its angle (see Weigh), so only its projection is
  // needed; Blend's expressions for one view of weight 1.
  auto interior = [&](int a, int b) {
    const int v = best[0];
    const ViewGeometry& g = geometry[v];
    const Block& image = cache.Get(pinned, 2 * v);
    for (int i = a + 1; i < b; ++i) {
      Eigen::Vector2d px;
      if ((lists[i] != lists[a] && lists[i] != lists[b]) || !project(g, points[i], &px)) {
        full(i);
        continue;
      }
      scene::RaySample& sample = out[i];
      sample.rgb =
          (Eigen::Vector3f::Zero() + 1.0f * SourceRgb(image, options.interpolation, px.x(), px.y()))
              .cwiseMax(0.0f)
              .cwiseMin(1.0f);
      sample.alpha = 1;
      sample.depth = static_cast<float>(0.0 + 1.0 * plane_t[i]);
    }
  };
  // Blocks between anchors, halved where the bounds do not separate.
  auto block = [&](auto& self, int a, int b) -> void {
    if (b - a < 2) return;
    if (separate(a, b)) {
      interior(a, b);
      return;
    }
    if (b - a < 4) {
      for (int i = a + 1; i < b; ++i) full(i);
      return;
    }
    const int mid = (a + b) / 2;
    anchor(mid);
    self(self, a, mid);
    self(self, mid, b);
  };
  constexpr double kAnchorPx = 16;
  int previous = 0;
  anchor(0);
  for (int i = 1; i < n; ++i) {
    const bool last = i == n - 1;
    if (!last && std::floor(segment.x[i] / kAnchorPx) == std::floor(segment.x[i - 1] / kAnchorPx)) {
      continue;
    }
    anchor(i);
    block(block, previous, i);
    previous = i;
  }
}

}  // namespace rayspace::lightfield

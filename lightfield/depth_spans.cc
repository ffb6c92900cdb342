// The depth-map proxy along the tiler's scanline runs (LightField::SampleSpans):
// Select at a mesh triangle's three vertex rays, the views they agree on, and
// per view the plane through the vertices' hits; each sample's hit is then the
// ray's crossing of a plane that the view's depth map is shown to hold around it
// (docs/lightfield.md, "Depth maps along runs"). A sample that cannot be shown so
// gets Select.
//
// What makes a hit the first one (the hit IntersectDepth's march finds). In a view,
// the depth taps that SurfaceDepth reads over the image segment from the march's
// start (the ray at 0.99 of the view's nearest depth, or its origin) to the hit's
// projection all lie on one plane (within kOnPlane of its depth) that the ray
// crosses from the camera's side: before the crossing the ray is in front of that
// plane, so in front of the view's surface everywhere the view sees it — in space
// that the view saw empty. No surface lies there (an exact depth map's surfaces
// are opaque), so the ray's first surface is at the crossing, to within the
// plane tolerance. One view (the anchor: the chosen view whose march segment is
// shortest) proves this; each other blended view only shows that its depth taps
// around the hit's projection lie on a plane through the hit (it sees the point:
// not occluded).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "lightfield/depth_intersection.h"
#include "lightfield/light_field_impl.h"
#include "render/copy_path.h"
#include "render/source_image.h"

namespace rayspace::lightfield {
namespace {

using Affine2 = std::array<double, 3>;     // LightField::Impl's
using Quadratic2 = std::array<double, 6>;  // LightField::Impl's

// Depth taps d lie on a plane of inverse depth iz where |d iz - 1| <= kOnPlane:
// exact depth maps of planar surfaces hold to float rounding (~1e-7) and the
// vertex hits that define a triangle's plane to their bisection (~1e-4 of the
// depth range in the worst case, a view's own pixel ray); 5e-4 of 80 m is 4 cm.
constexpr double kOnPlane = 5e-4;
// A plane whose inverse depth changes by more than this fraction per pixel
// would have depth cells that SurfaceDepth treats as discontinuous (3%, with the
// plane tolerance to spare): such (grazing) surfaces are left to Select.
constexpr double kMaxSlopePerPx = 0.025;
// Verified boxes in a view larger than this (pixels per side) are not checked.
constexpr double kMaxBoxPx = 64;
// Margin around the vertices' projections (pixels): interior samples of a
// curved (non-pinhole) ray map bulge slightly past them.
constexpr double kBoxMarginPx = 0.5;
// Taps read by the per-sample check of the anchor's march segment, at most.
constexpr int kMaxSegmentTaps = 36;
// Vertex rays are rounded to this many significant bits (see DepthAtVertex).
constexpr int kVertexBits = 24;
// The march starts at 0.99 of the view's nearest depth and ends at 1.01 of
// its farthest (IntersectDepth).
constexpr double kMarchStart = 0.99, kMarchEnd = 1.01;
// A march whose image segment is shorter than this (pixels) reads one point
// of the depth map: SurfaceDepth changes by at most its slope (< 3% per pixel)
// times this along it, 3e-8 of the depth.
constexpr double kPointPx = 1e-6;
// Along a ray the projection moves with 1 / z, so a march start and a hit
// (z >= depth_min) closer than kPointShare kPointPx bound the march's whole
// segment (to 1.01 depth_max) to kPointPx: (1 / 0.99 - 0) / (1 / 0.99 - 1) ~ 100.
constexpr double kPointShare = 1e-2;

double AtOffset(const Affine2& f, const Eigen::Vector2d& d) {
  return f[0] + f[1] * d.x() + f[2] * d.y();
}

// A plane in a view's camera frame, m . X = 1 (not through the centre), as the
// inverse depth over the view's pixels: iz(x, y) = a x + b y + e.
struct InversePlane {
  double a = 0, b = 0, e = 0;
  double At(double x, double y) const { return a * x + b * y + e; }
};

InversePlane InverseOfCameraPlane(const ViewGeometry& g, const Eigen::Vector3d& m) {
  InversePlane p;
  p.a = m.x() / g.fx;
  p.b = (m.y() - p.a * g.skew) / g.fy;
  p.e = m.z() - p.a * g.cx - p.b * g.cy;
  return p;
}

Eigen::Vector3d CameraPlaneOfInverse(const ViewGeometry& g, const InversePlane& p) {
  return {p.a * g.fx, p.a * g.skew + p.b * g.fy, p.a * g.cx + p.b * g.cy + p.e};
}

// The depth taps that SurfaceDepth reads anywhere in [lo, hi] along an axis of `size`.
// (Always inlined: the per-sample tap checks call it, 2% of the render as a call.)
__attribute__((always_inline)) inline void TapRange(double lo, double hi, int size, int* first,
                                                    int* last) {
  const double top = static_cast<double>(size - 1);
  *first = std::min(static_cast<int>(std::clamp(lo, 0.0, top)), std::max(size - 2, 0));
  *last = std::min(static_cast<int>(std::clamp(hi, 0.0, top)) + 1, size - 1);
}

// True if SurfaceDepth reads the anchor view's points (x, y) and (x1, y1) (in
// its box, at most kPointPx kPointShare apart, |dx| + |dy|) from one cell of its
// `cells`: then they are SurfaceDepthsClose (InterpolatedCells).
template <typename DepthTriangleView>
__attribute__((always_inline)) inline bool ReadFromInterpolatedCell(const DepthTriangleView& view,
                                                                    double x, double y, double x1,
                                                                    double y1) {
  // (SurfaceDepthsClose's first case needs them within 1e-5 pixels.)
  static_assert(kPointPx * kPointShare <= 1e-5);
  // (Both points are in the view's box, and cells are marked only where the
  // box is inside the map: so are they.)
  const Block& depth = *view.depth;
  int cx, cy, cx1, cy1, last;
  TapRange(x, x, depth.width, &cx, &last);
  TapRange(y, y, depth.height, &cy, &last);
  TapRange(x1, x1, depth.width, &cx1, &last);
  TapRange(y1, y1, depth.height, &cy1, &last);
  if (cx != cx1 || cy != cy1) return false;
  const int column = cx - view.taps[0], row = cy - view.taps[1];
  if (column < 0 || row < 0 || cx >= view.taps[2] || cy >= view.taps[3]) return false;
  return ((view.cells[row] >> column) & 1) != 0;
}

// True if 1 / p.At(x, y), evaluated in double at any (x, y) of `box` (x0, y0,
// x1, y1), exceeds z > 0. The exact inverse depth is affine: its extremes are
// at the corners. An evaluation is within a few roundings (2^-53) of
// |a x| + |b y| + |e| of the exact value, and 1 / iz within one of its own:
// 1e-12 of them is ample.
bool PlaneDepthPast(const InversePlane& p, const std::array<double, 4>& box, double z) {
  double iz_min = std::numeric_limits<double>::infinity(), iz_max = -iz_min, magnitude = 0;
  for (double y : {box[1], box[3]}) {
    for (double x : {box[0], box[2]}) {
      const double iz = p.At(x, y);
      iz_min = std::min(iz_min, iz);
      iz_max = std::max(iz_max, iz);
      magnitude = std::max(magnitude, std::abs(p.a * x) + std::abs(p.b * y) + std::abs(p.e));
    }
  }
  constexpr double kSlack = 1e-12;
  return iz_min - kSlack * magnitude > 0 && z * (iz_max + kSlack * magnitude) < 1 - kSlack;
}

// True if the plane's depth changes slowly enough over [x0, x1] x [y0, y1] for
// SurfaceDepth to interpolate it (and it is in front of the camera there).
bool Interpolated(const InversePlane& p, int x0, int x1, int y0, int y1) {
  double iz_min = std::numeric_limits<double>::infinity();
  for (int y : {y0, y1}) {
    for (int x : {x0, x1}) iz_min = std::min(iz_min, p.At(x, y));
  }
  return iz_min > 0 && std::abs(p.a) + std::abs(p.b) <= kMaxSlopePerPx * iz_min;
}

// Bit x - x0 set where tap (x, y) of [x0, x1] (at most 64) is a surface on the plane.
uint64_t RowOnPlane(const Block& depth, const InversePlane& p, int y, int x0, int x1) {
  const float* row = depth.depth.data() + static_cast<size_t>(y) * depth.width;
  const float a = static_cast<float>(p.a), row_e = static_cast<float>(p.b * y + p.e);
  const float tolerance = static_cast<float>(kOnPlane);
  uint64_t bits = 0;
  int x = x0;
#if defined(__SSE2__)
  // Four taps at a time in SSE lanes: the same float operations, so the same bits.
  const __m128 magnitude = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
  for (; x + 3 <= x1; x += 4) {
    const __m128 xs = _mm_cvtepi32_ps(_mm_setr_epi32(x, x + 1, x + 2, x + 3));
    const __m128 iz = _mm_add_ps(_mm_mul_ps(_mm_set1_ps(a), xs), _mm_set1_ps(row_e));
    const __m128 off = _mm_sub_ps(_mm_mul_ps(_mm_loadu_ps(row + x), iz), _mm_set1_ps(1.0f));
    const __m128 on = _mm_cmple_ps(_mm_and_ps(off, magnitude), _mm_set1_ps(tolerance));
    bits |= static_cast<uint64_t>(_mm_movemask_ps(on)) << (x - x0);
  }
#endif
  for (; x <= x1; ++x) {
    const bool on = std::abs(row[x] * (a * static_cast<float>(x) + row_e) - 1.0f) <= tolerance;
    bits |= static_cast<uint64_t>(on) << (x - x0);
  }
  return bits;
}

// The bits of [x0, x1] relative to x_first.
uint64_t Bits(int x0, int x1, int x_first) {
  const int n = x1 - x0 + 1;
  return (n >= 64 ? ~uint64_t{0} : (uint64_t{1} << n) - 1) << (x0 - x_first);
}

// True if every tap of [x0, x1] x [y0, y1] (rows of at most 64) is a surface
// on the plane and SurfaceDepth interpolates the plane there.
bool TapsOnPlane(const Block& depth, const InversePlane& p, int x0, int x1, int y0, int y1) {
  if (!Interpolated(p, x0, x1, y0, y1) || x1 - x0 >= 64) return false;
  const uint64_t all = Bits(x0, x1, x0);
  for (int y = y0; y <= y1; ++y) {
    if (RowOnPlane(depth, p, y, x0, x1) != all) return false;
  }
  return true;
}

}  // namespace

// A world plane n . X = c seen by a triangle's rays: t = alpha / beta, and the
// view's homogeneous pixel (U, V, W) of the crossing, all over s beta (see
// PlanTriangle in plane_spans.cc for the algebra), with e = s beta.
LightField::Impl::DepthPlaneMaps LightField::Impl::MapsOfPlane(const render::RaySpan& span,
                                                               const Eigen::Vector3d& q0,
                                                               const Eigen::Vector3d& n, double c,
                                                               const ViewGeometry& g) {
  DepthPlaneMaps maps;
  const Eigen::Matrix3d o_map = span.world_ray.topRows<3>();
  const Eigen::Matrix3d d_map = span.world_ray.bottomRows<3>();
  maps.alpha = AffineAt(c * span.denominator - n.transpose() * o_map, q0);
  maps.beta = AffineAt(n.transpose() * d_map, q0);
  maps.e = Product(AffineAt(span.denominator, q0), maps.beta);
  const Eigen::Matrix3d relative = g.cam_from_world * (o_map - g.center * span.denominator);
  const Eigen::Matrix3d direction = g.cam_from_world * d_map;
  std::array<Quadratic2, 3> h;
  for (int r = 0; r < 3; ++r) {
    const Quadratic2 a = Product(AffineAt(relative.row(r), q0), maps.beta);
    const Quadratic2 b = Product(maps.alpha, AffineAt(direction.row(r), q0));
    for (int k = 0; k < 6; ++k) h[r][k] = a[k] + b[k];
  }
  for (int k = 0; k < 6; ++k) {
    maps.pixel[0][k] = g.fx * h[0][k] + g.skew * h[1][k] + g.cx * h[2][k];
    maps.pixel[1][k] = g.fy * h[1][k] + g.cy * h[2][k];
    maps.pixel[2][k] = h[2][k];
  }
  return maps;
}

double RoundToVertexBits(double v) {
  uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  const uint64_t exponent = (bits >> 52) & 0x7ff;
  if (exponent != 0 && exponent != 0x7ff) {
    // A normal number: its 53-bit significand rounded to the top kVertexBits,
    // half away from zero (the magnitude's bits plus half the last kept bit,
    // truncated; a carry moves into the exponent, as the scaling does), the
    // same as the frexp form below, which the other numbers take.
    constexpr int kDropped = 53 - kVertexBits;
    bits += uint64_t{1} << (kDropped - 1);
    bits &= ~((uint64_t{1} << kDropped) - 1);
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  int e = 0;
  std::frexp(v, &e);
  return std::ldexp(std::round(std::ldexp(v, kVertexBits - e)), e - kVertexBits);
}

std::array<double, 6> VertexKey(const glc::Ray& ray) {
  return {RoundToVertexBits(ray.origin.x()),    RoundToVertexBits(ray.origin.y()),
          RoundToVertexBits(ray.origin.z()),    RoundToVertexBits(ray.direction.x()),
          RoundToVertexBits(ray.direction.y()), RoundToVertexBits(ray.direction.z())};
}

LightField::Impl::DepthVertex LightField::Impl::DepthAtVertex(const glc::Ray& ray_in,
                                                              Pinned& pinned) const {
  // The triangles that share a vertex give its ray from their own maps, equal up
  // to rounding: Select is run on the ray rounded to 24 bits (~6e-8 of each
  // component, micrometres), which they share but for a rounding boundary
  // between them. Each plan is thus a pure function of its own triangle, and
  // the render's table serves the triangles around a vertex with one Select.
  const std::array<double, 6> key = VertexKey(ray_in);
  return depth_vertices.Get(key, [&] {
    const glc::Ray ray = RayOfVertexKey(key);
    thread_local std::vector<Candidate> chosen;
    thread_local std::vector<double> weights;
    const Fallback fallback = Select(ray, pinned, chosen, weights);
    DepthVertex entry;
    // Only surface hits are planned (count 0 otherwise).
    if (fallback != Fallback::kNone || chosen.size() > kMaxTriangleViews) return entry;
    std::array<size_t, kMaxTriangleViews> order{};
    for (size_t j = 0; j < chosen.size(); ++j) order[j] = j;
    std::sort(order.begin(), order.begin() + chosen.size(),
              [&](size_t a, size_t b) { return chosen[a].view < chosen[b].view; });
    entry.count = chosen.size();
    for (size_t j = 0; j < chosen.size(); ++j) {
      entry.views[j] = chosen[order[j]].view;
      entry.weight[j] = weights[order[j]];
      entry.t[j] = chosen[order[j]].t;
    }
    return entry;
  });
}

void LightField::Impl::PlanDepthTriangle(const render::RaySpan& span, Pinned& pinned,
                                         DepthTrianglePlan& plan) const {
  // (Reused storage: only what the flags below declare is read.)
  plan.usable = false;
  plan.count = 0;
  plan.anchor = -1;
  // The plans prove that every sample gets the nearest-hit rule's answer; the
  // consensus of estimated maps is taken per ray.
  if (consensus) return;
  // (Copies of the table's entries.)
  std::array<DepthVertex, 3> vertices;
  std::array<glc::Ray, 3> rays;
  for (int corner = 0; corner < 3; ++corner) {
    const Eigen::Vector3d q(span.corners(0, corner), span.corners(1, corner), 1.0);
    Eigen::Matrix<double, 6, 1> value = span.world_ray * q;
    if (span.denominator != Eigen::RowVector3d(0, 0, 1)) value /= span.denominator.dot(q);
    rays[corner] = {value.head<3>(), value.tail<3>()};
    vertices[corner] = DepthAtVertex(rays[corner], pinned);
    if (vertices[corner].count == 0) return;
  }
  // The views: those of the vertices (ascending). With k = 1 they must agree;
  // with k > 1 the union of their views, as for the plane proxy (PlanTriangle):
  // a view weighs 0 at a vertex that does not blend it, where its hit is the
  // vertex ray's by the view's local plane (LocalDepthHit from the vertex's own
  // hits), and a view entering weighs at most kMaxEnteringWeight at the others.
  // Each sample still checks every view's hit (plane_hit, the 1 % rule of
  // Select in sample_at) and falls back to Select where they do not hold.
  for (int corner = 0; corner < 3; ++corner) {
    const DepthVertex& at = vertices[corner];
    for (size_t j = 0; j < at.count; ++j) {
      const size_t before = plan.count;
      if (!AddToViewUnion(at.views[j], plan.views, &plan.count) ||
          (corner > 0 && options.views == 1 && plan.count != before)) {
        plan.count = 0;
        return;
      }
    }
  }
  // Per corner and view: weight and hit.
  std::array<std::array<double, kMaxDepthViews>, 3> vertex_weight{}, vertex_t{};
  for (int corner = 0; corner < 3; ++corner) {
    const DepthVertex& at = vertices[corner];
    double t_mean = 0;
    for (size_t i = 0; i < at.count; ++i) t_mean += at.t[i] / static_cast<double>(at.count);
    for (size_t j = 0, i = 0; j < plan.count; ++j) {
      if (i < at.count && at.views[i] == plan.views[j]) {
        vertex_weight[corner][j] = at.weight[i];
        vertex_t[corner][j] = at.t[i++];
        continue;
      }
      Eigen::Vector2d pixel;
      if (!LocalDepthHit(rays[corner], plan.views[j], cache.Get(pinned, 2 * plan.views[j] + 1),
                         t_mean, false, &vertex_t[corner][j], &pixel)) {
        plan.count = 0;
        return;
      }
    }
  }
  if (!EnteringViewsAreLight(vertex_weight, plan.count, kMaxEnteringWeight)) {
    plan.count = 0;
    return;
  }
  for (size_t j = 0; j < plan.count; ++j) {
    plan.view[j].plane = plan.view[j].masked = plan.view[j].boxed = false;
    if (geometry[plan.views[j]].distorted) return;
  }
  Eigen::Matrix3d corners;
  corners.topRows<2>() = span.corners;
  corners.row(2).setOnes();
  if (!(std::abs(corners.determinant()) > 1e-9)) return;
  const Eigen::Matrix3d barycentric = corners.inverse();
  plan.origin = span.corners.col(0);
  const Eigen::Vector3d q0(plan.origin.x(), plan.origin.y(), 1.0);
  const std::array<Eigen::Vector2d, 3> offsets = {
      Eigen::Vector2d::Zero(), Eigen::Vector2d(span.corners.col(1) - span.corners.col(0)),
      Eigen::Vector2d(span.corners.col(2) - span.corners.col(0))};
  for (int corner = 0; corner < 3; ++corner) {
    if (!(AtOffset(AffineAt(span.denominator, q0), offsets[corner]) > 0)) return;
  }
  // Per view: the weights, the plane through the hits and its maps, the guess.
  double shortest = std::numeric_limits<double>::infinity();
  for (size_t j = 0; j < plan.count; ++j) {
    DepthTriangleView& view = plan.view[j];
    const int v = plan.views[j];
    const ViewGeometry& g = geometry[v];
    const Eigen::RowVector3d at_corners(vertex_weight[0][j], vertex_weight[1][j],
                                        vertex_weight[2][j]);
    view.weight = AffineAt(at_corners * barycentric, q0);
    view.image = &cache.Get(pinned, 2 * v);
    view.depth = &cache.Get(pinned, 2 * v + 1);
    view.t_guess = (vertex_t[0][j] + vertex_t[1][j] + vertex_t[2][j]) / 3;
    std::array<Eigen::Vector3d, 3> hit, start;
    double segment = 0;
    bool starts = true;
    for (int corner = 0; corner < 3; ++corner) {
      hit[corner] = rays[corner].origin + vertex_t[corner][j] * rays[corner].direction;
      const Eigen::Vector3d a = g.cam_from_world * (rays[corner].origin - g.center);
      const Eigen::Vector3d b = g.cam_from_world * rays[corner].direction;
      const double t_start = std::max((kMarchStart * view.depth->depth_min - a.z()) / b.z(), 0.0);
      start[corner] = rays[corner].origin + t_start * rays[corner].direction;
      const Eigen::Vector3d hit_in_cam = g.cam_from_world * (hit[corner] - g.center);
      const Eigen::Vector3d start_in_cam = a + t_start * b;
      starts = starts && b.z() > 0 && start_in_cam.z() > 0 && hit_in_cam.z() > 0;
      if (starts) {
        segment =
            std::max(segment, (CamToPixel(g, hit_in_cam) - CamToPixel(g, start_in_cam)).norm());
      }
    }
    if (starts && segment < shortest) {
      shortest = segment;
      plan.anchor = static_cast<int>(j);
    }
    Eigen::Vector3d n = (hit[1] - hit[0]).cross(hit[2] - hit[0]);
    if (!(n.norm() > 1e-12 * (hit[1] - hit[0]).norm() * (hit[2] - hit[0]).norm())) continue;
    n.normalize();
    const double c = n.dot(hit[0]);
    const double camera_side = n.dot(g.center) - c;
    if (!(std::abs(camera_side) > 1e-9 * (hit[0] - g.center).norm())) continue;
    view.maps = MapsOfPlane(span, q0, n, c, g);
    // Every ray of the triangle meets the plane coming from the camera's side
    // (beta and the denominator keep their signs over it: affine).
    bool crossing = true;
    for (int corner = 0; corner < 3; ++corner) {
      crossing = crossing && AtOffset(view.maps.beta, offsets[corner]) * camera_side < 0;
    }
    if (!crossing) continue;
    view.plane = true;
    const InversePlane surface = InverseOfCameraPlane(g, g.cam_from_world * n / (-camera_side));
    view.surface = {surface.a, surface.b, surface.e};
    view.start_hit = {hit, start};
  }
  // The boxes: the hits' projections (and for the anchor its march starts), with
  // a margin, in the image; checked against the plane tap by tap.
  for (size_t j = 0; j < plan.count; ++j) {
    DepthTriangleView& view = plan.view[j];
    if (!view.plane) continue;
    const ViewGeometry& g = geometry[plan.views[j]];
    const bool anchor = static_cast<int>(j) == plan.anchor;
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector2d hi = -lo;
    bool in_front = true;
    for (int side = 0; side < (anchor ? 2 : 1); ++side) {
      for (const Eigen::Vector3d& p : view.start_hit[side]) {
        const Eigen::Vector3d pc = g.cam_from_world * (p - g.center);
        in_front = in_front && pc.z() > 0;
        if (!in_front) break;
        const Eigen::Vector2d px = CamToPixel(g, pc);
        lo = lo.cwiseMin(px);
        hi = hi.cwiseMax(px);
      }
    }
    if (!in_front) continue;
    lo = (lo.array() - kBoxMarginPx).max(-0.5);
    hi = (hi.array() + kBoxMarginPx).min(Eigen::Array2d(g.width - 0.5, g.height - 0.5));
    if (!(hi.x() >= lo.x() && hi.y() >= lo.y()) || hi.x() - lo.x() > kMaxBoxPx ||
        hi.y() - lo.y() > kMaxBoxPx) {
      continue;
    }
    int x0, x1, y0, y1;
    TapRange(lo.x(), hi.x(), g.width, &x0, &x1);
    TapRange(lo.y(), hi.y(), g.height, &y0, &y1);
    const InversePlane surface{view.surface[0], view.surface[1], view.surface[2]};
    if (x1 - x0 >= 64 || y1 - y0 >= 64) continue;
    // Which taps lie on the plane: all (boxed), or some (masked: each sample
    // checks the taps it reads); none where SurfaceDepth would not interpolate
    // the plane. (The anchor is masked even then: its rays through its centre
    // are shown by the point's reading, for which the plane only names the
    // crossing.)
    const bool interpolated = Interpolated(surface, x0, x1, y0, y1);
    if (!interpolated && !anchor) continue;
    const uint64_t all = Bits(x0, x1, x0);
    bool boxed = interpolated;
    for (int y = y0; y <= y1; ++y) {
      view.mask[y - y0] = interpolated ? RowOnPlane(*view.depth, surface, y, x0, x1) : 0;
      boxed = boxed && view.mask[y - y0] == all;
    }
    view.taps = {x0, y0, x1, y1};
    view.box = {lo.x(), lo.y(), hi.x(), hi.y()};
    view.boxed = boxed;
    view.masked = true;
    if (anchor && !boxed) {
      // For the point's reading of rays through its centre (DepthTriangleSpan):
      // the interpolated cells where the box lies in the map, and whether the
      // plane is past the march start over the box.
      const Block& depth = *view.depth;
      const bool in_map = lo.x() >= -0.5 && lo.y() >= -0.5 && hi.x() <= depth.width - 0.5 &&
                          hi.y() <= depth.height - 0.5;
      for (int y = y0; y < y1; ++y) {
        view.cells[y - y0] = in_map ? InterpolatedCells(depth, y, x0, x1 - 1) : 0;
      }
      view.past_start = PlaneDepthPast(surface, view.box, kMarchStart * depth.depth_min);
    }
  }
  if (plan.anchor < 0) return;
  const DepthTriangleView& anchor = plan.view[plan.anchor];
  if (anchor.masked) {
    // The anchor's march starts: the plane z = 0.99 depth_min of its camera.
    const ViewGeometry& g = geometry[plan.views[plan.anchor]];
    const Eigen::Vector3d axis = g.cam_from_world.row(2).transpose();
    plan.start =
        MapsOfPlane(span, q0, axis, axis.dot(g.center) + kMarchStart * anchor.depth->depth_min, g);
  }
  plan.usable = true;
  return;
}

// The hit of `ray` in view `view_index` by its depth map's local plane, from a
// guess: the cell of SurfaceDepth's taps at the guess's projection gives a plane
// (inverse depth affine in the pixel, its fourth tap checked), the ray's crossing
// of it a new projection; where that stays in the cell, the cell's plane holds
// the hit. With `segment`, the taps over the march from its start to the hit
// are checked against the plane too (the proof of the file comment). False if
// the view does not show the hit so.
bool LightField::Impl::LocalDepthHit(const glc::Ray& ray, int view_index, const Block& depth,
                                     double t_guess, bool segment, double* t_hit,
                                     Eigen::Vector2d* pixel_hit) const {
  const ViewGeometry& g = geometry[view_index];
  if (depth.width < 2 || depth.height < 2 || !(depth.depth_min > 0)) return false;
  const Eigen::Vector3d a = g.cam_from_world * (ray.origin - g.center);
  const Eigen::Vector3d b = g.cam_from_world * ray.direction;
  if (segment && b.z() > 0) {
    // A ray through the view's centre (a source view's own pixel ray): its whole
    // march projects to one point, where SurfaceDepth is the same at both ends;
    // the march's crossing is where the ray's z reaches that depth.
    const double t0 = std::max((kMarchStart * depth.depth_min - a.z()) / b.z(), 0.0);
    const double t1 = (kMarchEnd * depth.depth_max - a.z()) / b.z();
    const Eigen::Vector3d x0 = a + t0 * b, x1 = a + t1 * b;
    if (x0.z() > 0 && t1 > t0) {
      const Eigen::Vector2d p0 = CamToPixel(g, x0), p1 = CamToPixel(g, x1);
      if ((p1 - p0).norm() <= kPointPx) {
        float depth_at_start;
        if (!SurfaceDepthsClose(depth, p0.x(), p0.y(), p1.x(), p1.y(), kOnPlane, &depth_at_start))
          return false;  // (or no surface)
        const double d0 = depth_at_start;
        *t_hit = (d0 - a.z()) / b.z();
        *pixel_hit = p0;  // (the march's one point)
        return *t_hit >= t0 && *t_hit <= t1 && InsideImage(g, p0);
      }
    }
  }
  double t = t_guess;
  int cell_x = -1, cell_y = -1, cell_x1 = -1, cell_y1 = -1;
  InversePlane plane;
  Eigen::Vector2d px;
  constexpr int kIterations = 4;
  for (int it = 0;; ++it) {
    const Eigen::Vector3d x = a + t * b;
    if (!(x.z() > 0)) return false;
    px = CamToPixel(g, x);
    if (!InsideImage(g, px)) return false;
    int x0, x1, y0, y1;
    TapRange(px.x(), px.x(), depth.width, &x0, &x1);
    TapRange(px.y(), px.y(), depth.height, &y0, &y1);
    if (x0 == cell_x && y0 == cell_y) break;
    if (it == kIterations) return false;
    cell_x = x0;
    cell_y = y0;
    const float* row0 = depth.depth.data() + static_cast<size_t>(y0) * depth.width;
    const float* row1 = depth.depth.data() + static_cast<size_t>(y1) * depth.width;
    const double d00 = row0[x0], d10 = row0[x1], d01 = row1[x0];
    if (!(d00 > 0 && d10 > 0 && d01 > 0)) return false;
    plane.a = 1 / d10 - 1 / d00;
    plane.b = 1 / d01 - 1 / d00;
    plane.e = 1 / d00 - plane.a * x0 - plane.b * y0;
    // The fourth tap on the plane, and the plane interpolated (TapsOnPlane for
    // one cell: three taps are on it by construction).
    const double iz11 = plane.At(x1, y1);
    if (!(std::abs(row1[x1] * iz11 - 1) <= kOnPlane)) return false;
    const double iz_min = std::min(std::min(1 / d00, 1 / d10), std::min(1 / d01, iz11));
    if (!(iz_min > 0 && std::abs(plane.a) + std::abs(plane.b) <= kMaxSlopePerPx * iz_min))
      return false;
    cell_x1 = x1;
    cell_y1 = y1;
    const Eigen::Vector3d m = CameraPlaneOfInverse(g, plane);
    const double mb = m.dot(b);
    if (!(mb > 0)) return false;  // not a crossing from the camera's side
    t = (1 - m.dot(a)) / mb;
    if (!(t > 0)) return false;
  }
  if (segment) {
    if (!(b.z() > 0)) return false;
    const double t_start = std::max((kMarchStart * depth.depth_min - a.z()) / b.z(), 0.0);
    if (!(t_start < t)) return false;
    const Eigen::Vector3d s = a + t_start * b;
    if (!(s.z() > 0)) return false;
    const Eigen::Vector2d ps = CamToPixel(g, s);
    int x0, x1, y0, y1;
    TapRange(std::min(ps.x(), px.x()), std::max(ps.x(), px.x()), depth.width, &x0, &x1);
    TapRange(std::min(ps.y(), px.y()), std::max(ps.y(), px.y()), depth.height, &y0, &y1);
    if (!InsideImage(g, ps) || (x1 - x0 + 1) * (y1 - y0 + 1) > kMaxSegmentTaps) return false;
    const bool in_cell = x0 == cell_x && y0 == cell_y && x1 == cell_x1 && y1 == cell_y1;
    if (!in_cell && !TapsOnPlane(depth, plane, x0, x1, y0, y1)) return false;
  }
  *t_hit = t;
  *pixel_hit = px;
  return true;
}

namespace {

// The crossings of four samples at offsets x along a row (RowMaps: LightField::Impl's):
// PlaneCrossings' t, pixel (u, v) and `shown` (its front: all lanes set or clear).
struct Crossings4 {
  Double4 t, u, v;
  Mask4 shown;
};

template <typename RowMaps>
__attribute__((always_inline)) inline Crossings4 CrossingsAt(const RowMaps& m, const Double4& x,
                                                             const std::array<double, 4>& box) {
  // AlongRow::At: f0 + x (f1 + x f2).
  Crossings4 c;
  c.t = (m.alpha.f0 + x * (m.alpha.f1 + x * m.alpha.f2)) /
        (m.beta.f0 + x * (m.beta.f1 + x * m.beta.f2));
  const Double4 w = m.w.f0 + x * (m.w.f1 + x * m.w.f2);
  const Double4 inverse = 1.0 / w;
  c.u = (m.u.f0 + x * (m.u.f1 + x * m.u.f2)) * inverse;
  c.v = (m.v.f0 + x * (m.v.f1 + x * m.v.f2)) * inverse;
  c.shown = (c.t > 0.0) & (w * (m.e.f0 + x * (m.e.f1 + x * m.e.f2)) > 0.0) & (c.u >= box[0]) &
            (c.v >= box[1]) & (c.u <= box[2]) & (c.v <= box[3]);
  return c;
}

// The march starts of AnchorCrossings for those samples, with their plane_t:
// t_start, its pixel and `ok`.
template <typename RowMaps>
__attribute__((always_inline)) inline Crossings4 StartsAt(const RowMaps& start, const Double4& x,
                                                          const Double4& plane_t,
                                                          const std::array<double, 4>& box) {
  Crossings4 c;
  const Double4 b = start.beta.f0 + x * (start.beta.f1 + x * start.beta.f2);
  c.t = (start.alpha.f0 + x * (start.alpha.f1 + x * start.alpha.f2)) / b;
  const Double4 w = start.w.f0 + x * (start.w.f1 + x * start.w.f2);
  c.u = (start.u.f0 + x * (start.u.f1 + x * start.u.f2)) / w;
  c.v = (start.v.f0 + x * (start.v.f1 + x * start.v.f2)) / w;
  c.shown = (c.t > 0.0) & (c.t < plane_t) & (b > 0.0) &
            (w * (start.e.f0 + x * (start.e.f1 + x * start.e.f2)) > 0.0) & (c.u >= box[0]) &
            (c.v >= box[1]) & (c.u <= box[2]) & (c.v <= box[3]);
  return c;
}

// Four doubles, and a mask's lanes as bytes 0 / 1 (one reduction of the lanes,
// not four extractions; lane k is byte k of the little-endian sum).
__attribute__((always_inline)) inline void Store(const Double4& value, double* to) {
  std::memcpy(to, &value, sizeof value);
}
__attribute__((always_inline)) inline void Store(const Mask4& mask, uint8_t* to) {
  static_assert(std::endian::native == std::endian::little);
  using Mask2 = int64_t __attribute__((vector_size(16)));
  const Mask4 bytes = mask & Mask4{1, 1 << 8, 1 << 16, 1 << 24};
  const Mask2 halves =
      __builtin_shufflevector(bytes, bytes, 0, 1) | __builtin_shufflevector(bytes, bytes, 2, 3);
  const uint32_t four = static_cast<uint32_t>(halves[0] | halves[1]);
  std::memcpy(to, &four, sizeof four);
}

}  // namespace

RAYSPACE_AVX_CLONES void LightField::Impl::PlaneCrossings(const RowMaps& m, const double* xi,
                                                          size_t padded,
                                                          const std::array<double, 4>& box,
                                                          double* t, double* px, double* py,
                                                          uint8_t* front) {
  for (size_t i = 0; i < padded; i += 4) {
    Double4 x;
    std::memcpy(&x, xi + i, sizeof x);
    const Crossings4 c = CrossingsAt(m, x, box);
    Store(c.t, t + i);
    Store(c.u, px + i);
    Store(c.v, py + i);
    Store(c.shown, front + i);
  }
}

RAYSPACE_AVX_CLONES void LightField::Impl::AnchorCrossings(const RowMaps& m, const RowMaps& start,
                                                           const double* xi, size_t padded,
                                                           const std::array<double, 4>& box,
                                                           double* t, double* px, double* py,
                                                           uint8_t* front, double* t_start,
                                                           double* sx, double* sy, uint8_t* ok) {
  for (size_t i = 0; i < padded; i += 4) {
    Double4 x;
    std::memcpy(&x, xi + i, sizeof x);
    const Crossings4 c = CrossingsAt(m, x, box);
    const Crossings4 s = StartsAt(start, x, c.t, box);
    Store(c.t, t + i);
    Store(c.u, px + i);
    Store(c.v, py + i);
    Store(c.shown, front + i);
    Store(s.t, t_start + i);
    Store(s.u, sx + i);
    Store(s.v, sy + i);
    Store(s.shown, ok + i);
  }
}

RAYSPACE_AVX_CLONES void LightField::Impl::AnchorHits(const RowMaps& m, const RowMaps& start,
                                                      const double* xi, size_t padded,
                                                      const std::array<double, 4>& box, double* t,
                                                      double* hx, double* hy, uint8_t* hit) {
  const Double4 none = {-1.0, -1.0, -1.0, -1.0};
  for (size_t i = 0; i < padded; i += 4) {
    Double4 x;
    std::memcpy(&x, xi + i, sizeof x);
    const Crossings4 c = CrossingsAt(m, x, box);
    const Mask4 shown = c.shown & StartsAt(start, x, c.t, box).shown;
    Store(c.t, t + i);
    Store(shown ? c.u : none, hx + i);
    Store(shown ? c.v : none, hy + i);
    Store(shown, hit + i);
  }
}

RAYSPACE_AVX_CLONES void LightField::Impl::PointCells(const double* px, const double* py,
                                                      const double* sx, const double* sy,
                                                      size_t padded, int width, int height,
                                                      const std::array<int, 4>& taps, double point,
                                                      int32_t* cell) {
  using Int4 = int32_t __attribute__((vector_size(16)));
  // TapRange's first tap of a point: min(int(clamp(v, 0, size - 1)), max(size - 2, 0)),
  // the same comparisons as std::clamp and the same truncation.
  auto first = [](const Double4& v, int size) {
    const double top = static_cast<double>(size - 1);
    const Double4 zero = {0, 0, 0, 0}, high = {top, top, top, top};
    const Double4 clamped = v < zero ? zero : (high < v ? high : v);
    const Int4 tap = __builtin_convertvector(clamped, Int4);
    const int cap = std::max(size - 2, 0);
    const Int4 caps = {cap, cap, cap, cap};
    return tap < caps ? tap : caps;
  };
  const Mask4 magnitude = {INT64_MAX, INT64_MAX, INT64_MAX, INT64_MAX};
  for (size_t i = 0; i < padded; i += 4) {
    Double4 x, y, x1, y1;
    std::memcpy(&x, px + i, sizeof x);
    std::memcpy(&y, py + i, sizeof y);
    std::memcpy(&x1, sx + i, sizeof x1);
    std::memcpy(&y1, sy + i, sizeof y1);
    // (As plane_hit's test: |sx - px| + |sy - py|, the magnitudes by their bits.)
    const Double4 dx = reinterpret_cast<Double4>(reinterpret_cast<Mask4>(x1 - x) & magnitude);
    const Double4 dy = reinterpret_cast<Double4>(reinterpret_cast<Mask4>(y1 - y) & magnitude);
    const Mask4 near = dx + dy <= point;
    const Int4 cx = first(x, width), cy = first(y, height);
    const Int4 same =
        (cx == first(x1, width)) & (cy == first(y1, height)) & __builtin_convertvector(near, Int4);
    // (Unsigned: a lane of no point, any value, wraps instead of overflowing.)
    using Unsigned4 = uint32_t __attribute__((vector_size(16)));
    const Unsigned4 column = reinterpret_cast<Unsigned4>(cx) - static_cast<uint32_t>(taps[0]);
    const Unsigned4 row = reinterpret_cast<Unsigned4>(cy) - static_cast<uint32_t>(taps[1]);
    const Int4 inside = (column < 64u) & (row < 64u);
    const Int4 code =
        (same & inside) != 0 ? reinterpret_cast<Int4>(row * 64u + column) : Int4{-1, -1, -1, -1};
    std::memcpy(cell + i, &code, sizeof code);
  }
}

bool LightField::Impl::DepthTriangleSpan(const render::RaySpan& span, const DepthTrianglePlan& plan,
                                         Pinned& pinned, std::span<scene::RaySample> out,
                                         FallbackCounts& fallbacks, float* rgba) const {
  // As PlaneTriangleRun: along the row, in xi = x - (the first vertex's x).
  const double dy = span.y - plan.origin.y();
  using Along = AlongRow;
  auto along_affine = [&](const Affine2& f) { return AlongAffine(f, dy); };
  auto along_quadratic = [&](const Quadratic2& f) { return AlongQuadratic(f, dy); };
  using Maps = RowMaps;
  auto along = [&](const DepthPlaneMaps& m) {
    return Maps{along_affine(m.alpha),       along_affine(m.beta),
                along_quadratic(m.e),        along_quadratic(m.pixel[0]),
                along_quadratic(m.pixel[1]), along_quadratic(m.pixel[2])};
  };
  std::array<Maps, kMaxDepthViews> maps;
  std::array<Along, kMaxDepthViews> weight;
  for (size_t j = 0; j < plan.count; ++j) {
    maps[j] = along(plan.view[j].maps);
    weight[j] = plan.count == 1 ? Along{1, 0, 0} : along_affine(plan.view[j].weight);
  }
  const Maps start = along(plan.start);
  const size_t anchor = static_cast<size_t>(plan.anchor);
  // Pass 1, per view with a mask and sample (PlaneCrossings, AnchorCrossings: four
  // samples at a time, the same bits as one at a time): the crossing of the
  // view's plane, its pixel and whether it is in front with that pixel in the
  // view's box; for the anchor, its march start too. Pass 2 (`sample_at`)
  // checks the taps. The arrays hold a multiple of 4 samples (those past the
  // span are computed and not used).
  const size_t n = static_cast<size_t>(span.count);
  const size_t padded = (n + 3) & ~size_t{3};
  // Per view j, at columns [kPerView j, kPerView (j + 1)) of `of` (each padded
  // long): t, px, py, and for the anchor t_start, sx, sy.
  enum Column { kT, kPx, kPy, kStart, kSx, kSy, kPerView };
  thread_local std::vector<double> xi_of, of;
  thread_local std::vector<uint8_t> front_of, start_of;
  auto grow = [](auto& v, size_t size) {
    if (v.size() < size) v.resize(size);
  };
  grow(xi_of, padded);
  grow(of, padded * kPerView * plan.count);
  grow(front_of, padded * plan.count);
  grow(start_of, padded);
  double* xi = xi_of.data();
  auto column = [&](size_t j, Column c) { return of.data() + (j * kPerView + c) * padded; };
#if defined(__SSE2__)
  for (size_t i = 0; i < padded; i += 2) {
    const __m128d index = _mm_set_pd(static_cast<double>(i + 1), static_cast<double>(i));
    _mm_storeu_pd(xi + i, _mm_sub_pd(_mm_add_pd(_mm_set1_pd(span.x),
                                                _mm_mul_pd(index, _mm_set1_pd(span.step))),
                                     _mm_set1_pd(plan.origin.x())));
  }
#else
  for (size_t i = 0; i < padded; ++i) {
    xi[i] = (span.x + static_cast<double>(i) * span.step) - plan.origin.x();
  }
#endif
  // One boxed (anchor) view into the row: plane_hit is front and march start
  // both shown, so pass 1 keeps just that and the hits' t and pixels
  // (AnchorHits: -1 where not a hit, as the kernel below takes them), in
  // front_of and start_of alike.
  const bool direct = options.interpolation == scene::Interpolation::kBilinear;
  const bool boxed_row =
      direct && rgba != nullptr && plan.count == 1 && plan.view[0].masked && plan.view[0].boxed;
  if (boxed_row) {
    AnchorHits(maps[0], start, xi, padded, plan.view[0].box, column(0, kT), column(0, kPx),
               column(0, kPy), front_of.data());
    std::memcpy(start_of.data(), front_of.data(), padded);
  }
  for (size_t j = 0; j < plan.count && !boxed_row; ++j) {
    if (!plan.view[j].masked) continue;
    if (j == anchor) {
      AnchorCrossings(maps[j], start, xi, padded, plan.view[j].box, column(j, kT), column(j, kPx),
                      column(j, kPy), front_of.data() + j * padded, column(j, kStart),
                      column(j, kSx), column(j, kSy), start_of.data());
      continue;
    }
    PlaneCrossings(maps[j], xi, padded, plan.view[j].box, column(j, kT), column(j, kPx),
                   column(j, kPy), front_of.data() + j * padded);
  }
  // True if the taps SurfaceDepth reads over [x0, x1] x [y0, y1] (view pixels,
  // in the view's box) are all on its plane.
  auto on_plane = [&](const DepthTriangleView& view, double x0, double y0, double x1, double y1)
      __attribute__((always_inline)) {
    if (view.boxed) return true;
    const Block& depth = *view.depth;
    int tx0, tx1, ty0, ty1;
    TapRange(x0, x1, depth.width, &tx0, &tx1);
    TapRange(y0, y1, depth.height, &ty0, &ty1);
    const uint64_t bits = Bits(tx0, tx1, view.taps[0]);
    for (int y = ty0; y <= ty1; ++y) {
      if ((view.mask[y - view.taps[1]] & bits) != bits) return false;
    }
    return true;
  };
  // The crossing of a view's plane at xi where the view's depth map holds the
  // plane (for the anchor, over its march from the start); false if not shown.
  // (Pass 1's values of sample i. Inlined into the one-view loop below: 5% of
  // its time was the call.) With hit_only (constant: the caller reads only the
  // answer and *px) the anchor's two shows are tried in the cheaper order: the
  // same answer (both are pure), and *t is not set.
  auto plane_hit = [&](size_t j, size_t i, double* t, Eigen::Vector2d* px, auto hit_only)
      __attribute__((always_inline)) {
    const DepthTriangleView& view = plan.view[j];
    if (!view.masked || !front_of[j * padded + i]) return false;
    *t = column(j, kT)[i];
    *px = Eigen::Vector2d(column(j, kPx)[i], column(j, kPy)[i]);
    if (j != anchor) return on_plane(view, px->x(), px->y(), px->x(), px->y());
    // The anchor's march from its start (shown, in the box) to the hit.
    if (!start_of[i]) return false;
    const double t_start = column(j, kStart)[i];
    const double sx = column(j, kSx)[i], sy = column(j, kSy)[i];
    auto taps_on_plane = [&] {
      return on_plane(view, std::min(sx, px->x()), std::min(sy, px->y()), std::max(sx, px->x()),
                      std::max(sy, px->y()));
    };
    // A ray through the anchor's centre (see LocalDepthHit): the march reads
    // one point, and the hit is where the ray's z (affine in t: z_start at
    // t_start, the plane's depth at *t) reaches its depth.
    const bool point = std::abs(sx - px->x()) + std::abs(sy - px->y()) <= kPointPx * kPointShare;
    auto point_hit = [&] {
      const Block& depth = *view.depth;
      // (Only the answer wanted: a point in one of the anchor's interpolated
      // cells needs no reading of the map.)
      double d0 = 0;
      if (!hit_only || !ReadFromInterpolatedCell(view, px->x(), px->y(), sx, sy)) {
        float depth_at_hit;
        if (!SurfaceDepthsClose(depth, px->x(), px->y(), sx, sy, kOnPlane, &depth_at_hit))
          return false;
        d0 = depth_at_hit;
      }
      if (hit_only && view.past_start) return true;
      const double z_start = kMarchStart * depth.depth_min;
      const double z_plane =
          1 / (view.surface[0] * px->x() + view.surface[1] * px->y() + view.surface[2]);
      if (!(z_plane > z_start)) return false;
      if (!hit_only) *t = t_start + (d0 - z_start) / (z_plane - z_start) * (*t - t_start);
      return true;
    };
    // (Of a masked anchor's rays through its centre, most that are shown are
    // shown by the point's reading, not by the taps: it goes first.)
    if (hit_only) return view.boxed || (point && point_hit()) || taps_on_plane();
    return taps_on_plane() || (point && point_hit());
  };
  thread_local std::vector<Candidate> chosen;
  thread_local std::vector<double> weights;
  // (One loop per view count kind: with one view, the compiler drops the
  // blending loops.)
  auto sample_at = [&](auto single, int i) {
    const size_t count = single ? 1 : plan.count;
    {
      std::array<double, kMaxDepthViews> t;
      std::array<Eigen::Vector2d, kMaxDepthViews> px;
      bool shown = true;
      bool local = false;  // the ray is needed (a view's hit by its local plane)
      glc::Ray ray;
      for (size_t j = 0; j < count && shown; ++j) {
        if (plane_hit(j, static_cast<size_t>(i), &t[j], &px[j], std::false_type{})) continue;
        if (!local) ray = span.Ray(i);
        local = true;
        const DepthTriangleView& view = plan.view[j];
        double guess = view.t_guess;
        if (view.plane) {
          const double g = maps[j].alpha.At(xi[i]) / maps[j].beta.At(xi[i]);
          if (g > 0 && std::isfinite(g)) guess = g;
        }
        shown = LocalDepthHit(ray, plan.views[j], *view.depth, guess, j == anchor, &t[j], &px[j]);
      }
      // Select would drop a view whose hit is farther than the nearest by over
      // 1% of its distance: where the views' hits are not that close, Select.
      if (shown && count > 1) {
        if (!local) ray = span.Ray(i);
        const double t_min = *std::min_element(t.begin(), t.begin() + count);
        const double t_max = *std::max_element(t.begin(), t.begin() + count);
        const Eigen::Vector3d p = ray.origin + t_min * ray.direction;
        for (size_t j = 0; j < count && shown; ++j) {
          shown = (t_max - t_min) * ray.direction.norm() <=
                  0.01 * (p - geometry[plan.views[j]].center).norm();
        }
      }
      scene::RaySample& sample = out[i];
      if (!shown) {
        fallbacks.Add(Select(span.Ray(i), pinned, chosen, weights));
        sample = Blend(pinned, chosen, weights);
        if (rgba != nullptr) render::RaySpanSource::WriteRgba(sample, rgba + 4 * i);
        return;
      }
      alignas(16) float rgb[4] = {0, 0, 0, 0};
      double depth = 0;
      for (size_t j = 0; j < count; ++j) {
        const Block& image = *plan.view[j].image;
        const double w = single ? 1.0 : weight[j].At(xi[i]);
        render::AddSampleRgb8(options.interpolation, image.rgb.data(), image.width, image.height,
                              px[j].x(), px[j].y(), static_cast<float>(w), rgb);
        depth += w * t[j];
      }
      sample.rgb = Eigen::Vector3f(rgb[0], rgb[1], rgb[2]).cwiseMax(0.0f).cwiseMin(1.0f);
      sample.alpha = 1;
      sample.depth = static_cast<float>(depth);
      if (rgba != nullptr) render::RaySpanSource::WriteRgba(sample, rgba + 4 * i);
    }
  };
  if (plan.count > 1) {
    rgba = nullptr;
    for (int i = 0; i < span.count; ++i) sample_at(std::false_type{}, i);
    return false;
  }
  // One view, bilinear: where plane_hit shows the hit and the view's taps are
  // inside its image, sample_at's answer directly (AddBilinearRgb8's fast case
  // with weight 1).
  const Block& image = *plan.view[0].image;
  if (boxed_row) {
    for (size_t i = n; i < padded; ++i) column(0, kPx)[i] = column(0, kPy)[i] = -1.0;
    BilinearIntoRow(image.rgb.data(), image.width, image.height, column(0, kPx), column(0, kPy),
                    front_of.data(), n, reinterpret_cast<cv::Vec4f*>(rgba),
                    [&](size_t i) { sample_at(std::true_type{}, static_cast<int>(i)); });
    return true;
  }
  if (direct && rgba != nullptr) {
    // Into the row: the hits plane_hit shows (their pixels), CopyRow's kernel
    // over them (the same bits as below), sample_at for the rest.
    thread_local std::vector<double> hx_of, hy_of;
    thread_local std::vector<uint8_t> hit_of;
    grow(hx_of, padded);
    grow(hy_of, padded);
    grow(hit_of, padded);
    // (A masked anchor past its march start over its box: a hit and march
    // start in one of its marked cells is shown by the point's reading, as
    // plane_hit finds it; PointCells gives their cells four at a time.)
    const DepthTriangleView& view = plan.view[0];
    const bool cells = view.masked && anchor == 0 && !view.boxed && view.past_start;
    thread_local std::vector<int32_t> cell_of;
    if (cells) {
      grow(cell_of, padded);
      PointCells(column(0, kPx), column(0, kPy), column(0, kSx), column(0, kSy), padded,
                 view.depth->width, view.depth->height, view.taps, kPointPx * kPointShare,
                 cell_of.data());
    }
    const int rows = view.taps[3] - view.taps[1], columns = view.taps[2] - view.taps[0];
    for (size_t i = 0; i < n; ++i) {
      const int32_t cell = cells ? cell_of[i] : -1;
      if (cell >= 0 && (front_of[i] & start_of[i]) != 0 && cell / 64 < rows &&
          cell % 64 < columns && ((view.cells[cell / 64] >> (cell % 64)) & 1) != 0) {
        hit_of[i] = 1;
        hx_of[i] = column(0, kPx)[i];
        hy_of[i] = column(0, kPy)[i];
        continue;
      }
      double t;
      Eigen::Vector2d px;
      hit_of[i] = plane_hit(0, i, &t, &px, std::true_type{});
      hx_of[i] = hit_of[i] ? px.x() : -1.0;  // (not a hit: left by the kernel)
      hy_of[i] = hit_of[i] ? px.y() : -1.0;
    }
    for (size_t i = n; i < padded; ++i) hx_of[i] = hy_of[i] = -1.0;
    BilinearIntoRow(image.rgb.data(), image.width, image.height, hx_of.data(), hy_of.data(),
                    hit_of.data(), n, reinterpret_cast<cv::Vec4f*>(rgba),
                    [&](size_t i) { sample_at(std::true_type{}, static_cast<int>(i)); });
    return true;
  }
  rgba = nullptr;
  for (int i = 0; i < span.count; ++i) {
#if defined(__SSE2__)
    double t;
    Eigen::Vector2d px;
    __m128 value;
    if (direct && plane_hit(0, static_cast<size_t>(i), &t, &px, std::false_type{}) &&
        InteriorBilinear(image.rgb.data(), image.width, image.height, px.x(), px.y(), &value)) {
      alignas(16) float rgb[4];
      const __m128 sum = _mm_add_ps(_mm_setzero_ps(), _mm_mul_ps(_mm_set1_ps(1.0f), value));
      _mm_store_ps(rgb, _mm_min_ps(_mm_max_ps(sum, _mm_setzero_ps()), _mm_set1_ps(1.0f)));
      scene::RaySample& sample = out[i];
      sample.rgb = Eigen::Vector3f(rgb[0], rgb[1], rgb[2]);
      sample.alpha = 1;
      sample.depth = static_cast<float>(0.0 + 1.0 * t);
      continue;
    }
#endif
    sample_at(std::true_type{}, i);
  }
  return false;
}

void LightField::Impl::DepthSpans(std::span<const render::RaySpan> spans, Pinned& pinned,
                                  std::span<scene::RaySample> out, FallbackCounts& fallbacks,
                                  std::span<float* const> rgba, std::span<uint8_t> written) const {
  // The plans of the triangles met in this call (ids name triangles within it).
  // (Kept from call to call: a plan's storage is reused, not reallocated.)
  thread_local std::vector<DepthTrianglePlan> plans;
  thread_local std::vector<int> plan_triangle;  // plans[i] is of triangle plan_triangle[i]
  plan_triangle.clear();
  thread_local std::vector<Candidate> chosen;
  thread_local std::vector<double> weights;
  size_t offset = 0;
  for (size_t s = 0; s < spans.size(); ++s) {
    const render::RaySpan& span = spans[s];
    const std::span<scene::RaySample> span_out = out.subspan(offset, span.count);
    offset += span.count;
    const DepthTrianglePlan* plan = nullptr;
    if (span.triangle >= 0) {
      // (Recent triangles first: a tile row meets a few triangles in turn.)
      size_t index = plan_triangle.size();
      while (index > 0 && plan_triangle[index - 1] != span.triangle) --index;
      if (index == 0) {
        if (plans.size() == plan_triangle.size()) plans.emplace_back();
        PlanDepthTriangle(span, pinned, plans[plan_triangle.size()]);
        plan_triangle.push_back(span.triangle);
        index = plan_triangle.size();
      }
      plan = &plans[index - 1];
    }
    if (plan != nullptr && plan->usable) {
      const bool direct = DepthTriangleSpan(span, *plan, pinned, span_out, fallbacks,
                                            rgba.empty() ? nullptr : rgba[s]);
      if (!written.empty()) written[s] = direct;
      continue;
    }
    for (int i = 0; i < span.count; ++i) {
      fallbacks.Add(Select(span.Ray(i), pinned, chosen, weights));
      span_out[i] = Blend(pinned, chosen, weights);
    }
  }
}

}  // namespace rayspace::lightfield

#include "lightfield/depth_intersection.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>

#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

namespace rayspace::lightfield {
namespace {

// Depth cells whose 4 samples differ by more than this fraction of the nearest
// are depth discontinuities (object edges): bilinear interpolation there would
// invent "curtain" surfaces. 3% keeps facades seen more than ~4 degrees off
// grazing continuous (their per-pixel depth step is < 2% at 50 m and f = 550 px).
constexpr float kDiscontinuity = 0.03f;

// Where SurfaceDepthAt reads the map at (x, y): the cell of its four taps and
// the offsets in it. Two points with the same cell and the same sides of the
// cell's middle (ax, ay < 0.5) are read from the same taps in the same way.
struct Reading {
  int x0, y0, x1, y1;
  float ax, ay;
};

inline bool InsideMap(const Block& b, double x, double y) {
  return !(x < -0.5 || y < -0.5 || x > b.width - 0.5 || y > b.height - 0.5);
}

inline Reading ReadingAt(const Block& b, double x, double y) {
  const double xc = std::clamp(x, 0.0, static_cast<double>(b.width - 1));
  const double yc = std::clamp(y, 0.0, static_cast<double>(b.height - 1));
  Reading r;
  r.x0 = std::min(static_cast<int>(xc), std::max(b.width - 2, 0));
  r.y0 = std::min(static_cast<int>(yc), std::max(b.height - 2, 0));
  r.x1 = std::min(r.x0 + 1, b.width - 1);
  r.y1 = std::min(r.y0 + 1, b.height - 1);
  r.ax = static_cast<float>(xc - r.x0);
  r.ay = static_cast<float>(yc - r.y0);
  return r;
}

// SurfaceDepthAt of a reading inside the map; *bilinear: the cell is continuous.
inline float DepthOfReading(const Block& b, const Reading& r, bool* bilinear) {
  const float d00 = b.depth[static_cast<size_t>(r.y0) * b.width + r.x0];
  const float d10 = b.depth[static_cast<size_t>(r.y0) * b.width + r.x1];
  const float d01 = b.depth[static_cast<size_t>(r.y1) * b.width + r.x0];
  const float d11 = b.depth[static_cast<size_t>(r.y1) * b.width + r.x1];
  const float ax = r.ax, ay = r.ay;
  const float lo = std::min(std::min(d00, d10), std::min(d01, d11));
  const float hi = std::max(std::max(d00, d10), std::max(d01, d11));
  *bilinear = lo > 0 && hi - lo <= kDiscontinuity * lo;
  if (*bilinear) {
    return (1 - ay) * ((1 - ax) * d00 + ax * d10) + ay * ((1 - ax) * d01 + ax * d11);
  }
  const float nearest = ay < 0.5f ? (ax < 0.5f ? d00 : d10) : (ax < 0.5f ? d01 : d11);
  return nearest > 0 ? nearest : std::numeric_limits<float>::infinity();
}

// SurfaceDepth, inlined into the march.
inline float SurfaceDepthAt(const Block& b, double x, double y) {
  if (!InsideMap(b, x, y)) return std::numeric_limits<float>::infinity();
  bool bilinear;
  return DepthOfReading(b, ReadingAt(b, x, y), &bilinear);
}

bool SameCell(const Reading& a, const Reading& b) { return a.x0 == b.x0 && a.y0 == b.y0; }

bool SameSides(const Reading& a, const Reading& b) {
  return (a.ax < 0.5f) == (b.ax < 0.5f) && (a.ay < 0.5f) == (b.ay < 0.5f);
}

// Two points of one cell at most kNearPx apart (pixels, |dx| + |dy|) where the
// cell interpolates: their SurfaceDepths differ by at most kNearSpread of either.
// The cell's slope (< 3% of its nearest depth per pixel, kDiscontinuity) moves
// the depth by 3e-7 of it over 1e-5 pixels (the offsets' rounding to float,
// 2^-25 each, adds 4e-9); the float evaluation of the bilinear sum of positive
// terms rounds each of the two by at most 6 x 2^-24 of it, 3.6e-7: 1.03e-6 in all.
constexpr double kNearPx = 1e-5;
constexpr double kNearSpread = 2e-6;

// True if SurfaceDepthAt reads every point of the image segment pa -> pb (at
// most kNearPx long, |dx| + |dy|; widened by 1e-9 pixels for the rounding of
// the march's points on it) from one cell in one way, to a finite depth: *d,
// the depth at pa, and *margin, a bound on |SurfaceDepth - *d| over the
// segment: kNearSpread *d in an interpolating cell, -1 at one nearest tap
// (the same bits everywhere).
bool OneReading(const Block& b, const Eigen::Vector2d& pa, const Eigen::Vector2d& pb, double* d,
                double* margin) {
  constexpr double kWiden = 1e-9;
  if (!(std::abs(pb.x() - pa.x()) + std::abs(pb.y() - pa.y()) + 4 * kWiden <= kNearPx)) {
    return false;
  }
  const double x_lo = std::min(pa.x(), pb.x()) - kWiden, x_hi = std::max(pa.x(), pb.x()) + kWiden;
  const double y_lo = std::min(pa.y(), pb.y()) - kWiden, y_hi = std::max(pa.y(), pb.y()) + kWiden;
  if (!InsideMap(b, x_lo, y_lo) || !InsideMap(b, x_hi, y_hi)) return false;
  // (The cell and the sides of its middle are monotone in x and y.)
  const Reading lo = ReadingAt(b, x_lo, y_lo), hi = ReadingAt(b, x_hi, y_hi);
  if (!SameCell(lo, hi)) return false;
  bool bilinear;
  const float depth = DepthOfReading(b, ReadingAt(b, pa.x(), pa.y()), &bilinear);
  if (!std::isfinite(depth)) return false;
  if (!bilinear && !SameSides(lo, hi)) return false;
  *d = depth;
  *margin = bilinear ? kNearSpread * depth : -1.0;
  return true;
}

}  // namespace

float SurfaceDepth(const Block& b, double x, double y) { return SurfaceDepthAt(b, x, y); }

bool SurfaceDepthsClose(const Block& b, double x, double y, double x1, double y1, double tolerance,
                        float* depth) {
  const bool inside = InsideMap(b, x, y);
  const Reading r = ReadingAt(b, x, y);
  bool bilinear = false;
  *depth = inside ? DepthOfReading(b, r, &bilinear) : std::numeric_limits<float>::infinity();
  const double d0 = *depth;
  if (inside && InsideMap(b, x1, y1) && std::abs(x1 - x) + std::abs(y1 - y) <= kNearPx) {
    const Reading r1 = ReadingAt(b, x1, y1);
    if (SameCell(r, r1)) {
      // The same taps: interpolated, finite and within kNearSpread of each
      // other; or the same nearest tap, the same bits.
      if (bilinear && tolerance >= kNearSpread && std::isfinite(d0)) return true;
      // (A nearest tap is > 0 or, unknown, infinite: its own difference is 0.)
      if (!bilinear && SameSides(r, r1)) return std::isfinite(d0) && tolerance >= 0;
    }
  }
  return std::abs(SurfaceDepthAt(b, x1, y1) - d0) <= tolerance * d0;
}

uint64_t InterpolatedCells(const Block& b, int y, int x0, int x1) {
  const float* row0 = b.depth.data() + static_cast<size_t>(y) * b.width;
  const float* row1 = row0 + b.width;
  // Taps in (0, FLT_MAX / 4] (no NaN: min and max are exact in any order, as
  // DepthOfReading's; the bilinear sum of such taps stays finite).
  constexpr float kLargest = std::numeric_limits<float>::max() / 4;
  uint64_t bits = 0;
  int x = x0;
#if defined(__SSE2__)
  // Four cells at a time in SSE lanes: the same float operations, so the same bits.
  auto valid = [&](__m128 d) {
    return _mm_and_ps(_mm_cmpgt_ps(d, _mm_setzero_ps()), _mm_cmple_ps(d, _mm_set1_ps(kLargest)));
  };
  for (; x + 3 <= x1; x += 4) {
    const __m128 d00 = _mm_loadu_ps(row0 + x), d10 = _mm_loadu_ps(row0 + x + 1);
    const __m128 d01 = _mm_loadu_ps(row1 + x), d11 = _mm_loadu_ps(row1 + x + 1);
    const __m128 lo = _mm_min_ps(_mm_min_ps(d00, d10), _mm_min_ps(d01, d11));
    const __m128 hi = _mm_max_ps(_mm_max_ps(d00, d10), _mm_max_ps(d01, d11));
    const __m128 all_valid =
        _mm_and_ps(_mm_and_ps(valid(d00), valid(d10)), _mm_and_ps(valid(d01), valid(d11)));
    const __m128 close =
        _mm_cmple_ps(_mm_sub_ps(hi, lo), _mm_mul_ps(_mm_set1_ps(kDiscontinuity), lo));
    bits |= static_cast<uint64_t>(_mm_movemask_ps(_mm_and_ps(all_valid, close))) << (x - x0);
  }
#endif
  for (; x <= x1; ++x) {
    const float d[4] = {row0[x], row0[x + 1], row1[x], row1[x + 1]};
    bool all_valid = true;
    for (float v : d) all_valid = all_valid && v > 0 && v <= kLargest;
    const float lo = std::min(std::min(d[0], d[1]), std::min(d[2], d[3]));
    const float hi = std::max(std::max(d[0], d[1]), std::max(d[2], d[3]));
    const bool close = hi - lo <= kDiscontinuity * lo;
    bits |= static_cast<uint64_t>(all_valid && close) << (x - x0);
  }
  return bits;
}

bool NothingAround(const Block& b, double x, double y) {
  const double xc = std::clamp(x, 0.0, static_cast<double>(b.width - 1));
  const double yc = std::clamp(y, 0.0, static_cast<double>(b.height - 1));
  const int x0 = std::min(static_cast<int>(xc), std::max(b.width - 2, 0));
  const int y0 = std::min(static_cast<int>(yc), std::max(b.height - 2, 0));
  for (int yy = std::max(y0 - 1, 0); yy <= std::min(y0 + 2, b.height - 1); ++yy) {
    for (int xx = std::max(x0 - 1, 0); xx <= std::min(x0 + 2, b.width - 1); ++xx) {
      if (b.depth[static_cast<size_t>(yy) * b.width + xx] != 0) return false;
    }
  }
  return true;
}

int MarchSteps(const Eigen::Vector2d& pa, const Eigen::Vector2d& pb) {
  const double span = (pb - pa).norm();  // clamped before the cast (it may be huge, or NaN)
  return span < 8192 ? std::clamp(static_cast<int>(std::ceil(span)) + 1, 2, 8192) : 8192;
}

bool IntersectDepth(const glc::Ray& ray, const ViewGeometry& g, const Block& depth, double t_min,
                    double t_max, double* t_hit, Eigen::Vector2d* pixel_hit) {
  if (depth.depth_max <= 0) return false;
  // The ray in the camera frame: X(t) = a + t b.
  const Eigen::Vector3d a = g.cam_from_world * (ray.origin - g.center);
  const Eigen::Vector3d b = g.cam_from_world * ray.direction;
  // The part of the ray (t > 0) within the view's depth range (z along the
  // optical axis), widened by 1% so the range's extreme surfaces are hit.
  const double z_lo = 0.99 * depth.depth_min, z_hi = 1.01 * depth.depth_max;
  if (std::abs(b.z()) < 1e-12 * b.norm()) return false;  // parallel to the image plane
  double t0 = (z_lo - a.z()) / b.z(), t1 = (z_hi - a.z()) / b.z();
  if (t0 > t1) std::swap(t0, t1);
  t0 = std::max(t0, t_min);
  t1 = std::min(t1, t_max);
  if (!(t1 > t0)) return false;
  const Eigen::Vector3d xa = a + t0 * b, xb = a + t1 * b;
  if (!(xa.z() > 0) || !(xb.z() > 0)) return false;
  // March with the image point moving linearly (perspective-correct: 1/z is
  // linear in the image), <= ~1 pixel per step.
  const Eigen::Vector2d pa = CamToPixel(g, xa), pb = CamToPixel(g, xb);
  const int steps = MarchSteps(pa, pb);
  const Eigen::Vector3d qa = xa / xa.z(), qb = xb / xb.z();
  const double ia = 1 / xa.z(), ib = 1 / xb.z();
  auto point = [&](double lambda, double* z) {
    const double inv_z = (1 - lambda) * ia + lambda * ib;
    *z = 1 / inv_z;
    return Eigen::Vector3d(((1 - lambda) * qa + lambda * qb) * *z);  // q: x/z, linear in the image
  };
  // f = ray z - surface z: negative in front of the surface; with the pixel and z
  // of the ray's point.
  struct Sample {
    double f;
    Eigen::Vector2d px;
    double z;
  };
  auto f = [&](double lambda) {
    Sample s;
    const Eigen::Vector3d x = point(lambda, &s.z);
    s.px = CamToPixel(g, x);
    s.f = s.z - SurfaceDepthAt(depth, s.px.x(), s.px.y());
    return s;
  };
  // The march: `at` gives each step's and halving's sample (its f decides),
  // `exact` whether those are the samples themselves (else the crossing's is
  // evaluated in full: the residual, pixel and z that the answer reports).
  // 1 hit, 0 none, -1 left undecided (at's `undecided` set: see below).
  bool undecided = false;
  auto march = [&](auto&& at, bool exact) {
    double previous_lambda = 0;
    // in_front: the previous step was in front of the view's surface. Behind it
    // (at the start, or after a curtain) the view does not know what the ray
    // meets; we continue to where the ray comes out in front again and take the
    // next crossing (a surface hidden from this view may be missed there; other
    // views that see it report a nearer hit, which wins).
    bool in_front = at(0.0).f < 0;
    for (int i = 1; i <= steps; ++i) {
      const double lambda = static_cast<double>(i) / steps;
      const Sample at_lambda = at(lambda);
      if (!exact && undecided) return -1;
      if (!(at_lambda.f >= 0)) {  // in front (or no surface: -inf)
        previous_lambda = lambda;
        in_front = true;
        continue;
      }
      if (!in_front) {
        previous_lambda = lambda;
        continue;
      }
      in_front = false;
      // Refine the crossing by bisection: 12 halvings of <= 1 pixel, keeping the
      // sample at the upper end (its f is the crossing's residual). Two halvings
      // per round: the midpoint and both midpoints of its halves are evaluated
      // together (independent divisions, not one chain of dependent ones), and
      // the halving picks the one that a single halving would evaluate next —
      // the same points, so the same bits.
      double lo = previous_lambda, hi = lambda;
      Sample at_hi = at_lambda;
      for (int it = 0; it < 12; it += 2) {
        const double mid = 0.5 * (lo + hi);
        const double left = 0.5 * (lo + mid), right = 0.5 * (mid + hi);
        const Sample at_mid = at(mid), at_left = at(left), at_right = at(right);
        if (at_mid.f >= 0) {
          hi = mid;
          at_hi = at_mid;
          if (at_left.f >= 0) {
            hi = left;
            at_hi = at_left;
          } else {
            lo = left;
          }
        } else {
          lo = mid;
          if (at_right.f >= 0) {
            hi = right;
            at_hi = at_right;
          } else {
            lo = right;
          }
        }
      }
      if (!exact && undecided) return -1;
      if (!exact) at_hi = f(hi);
      previous_lambda = lambda;
      // A crossing with a jump (the ray passes behind a discontinuity "curtain"
      // at an edge) is not a surface this view sees: march on.
      if (!(std::abs(at_hi.f) <= 0.01 * at_hi.z)) continue;
      if (!InsideImage(g, at_hi.px)) return 0;
      *t_hit = (at_hi.z - a.z()) / b.z();
      *pixel_hit = at_hi.px;
      return 1;
    }
    return 0;
  };
  // A segment that SurfaceDepth reads as one depth d (a ray through the view's
  // centre projects to a point): the march's decisions need only the ray's z,
  // f = z - d, wherever z is farther from d than SurfaceDepth moves over the
  // segment (`margin`; none for a nearest tap: the same bits). A z that close
  // leaves the march undecided, and it is run in full. Either way the same
  // points decide the same way: the same answer.
  double point_depth = 0, margin = 0;
  if (!g.distorted && OneReading(depth, pa, pb, &point_depth, &margin)) {
    auto at_z = [&](double lambda) {
      Sample s;
      s.z = 1 / ((1 - lambda) * ia + lambda * ib);  // point()'s z
      s.px.setZero();                               // (not read: the crossing is evaluated in full)
      s.f = s.z - point_depth;
      if (std::abs(s.f) <= margin) undecided = true;
      return s;
    };
    const int answer = march(at_z, false);
    if (answer >= 0) return answer == 1;
  }
  return march(f, true) == 1;
}

}  // namespace rayspace::lightfield

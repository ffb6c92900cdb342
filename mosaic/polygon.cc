#include "mosaic/polygon.h"

#include <algorithm>
#include <cmath>

namespace rayspace::mosaic {
namespace {

// Tolerance of the polygon predicates, in pixels: far below any pixel-level
// quantity, far above rounding of coordinates up to ~1e6 px.
constexpr double kPolygonEps = 1e-9;

bool OnSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::min(a.x(), b.x()) - kPolygonEps <= p.x() &&
         p.x() <= std::max(a.x(), b.x()) + kPolygonEps &&
         std::min(a.y(), b.y()) - kPolygonEps <= p.y() &&
         p.y() <= std::max(a.y(), b.y()) + kPolygonEps;
}

bool SegmentsIntersect(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2,
                       const Eigen::Vector2d& q1, const Eigen::Vector2d& q2) {
  const double d1 = Cross(q2 - q1, p1 - q1), d2 = Cross(q2 - q1, p2 - q1);
  const double d3 = Cross(p2 - p1, q1 - p1), d4 = Cross(p2 - p1, q2 - p1);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    return true;
  }
  if (d1 == 0 && OnSegment(p1, q1, q2)) return true;
  if (d2 == 0 && OnSegment(p2, q1, q2)) return true;
  if (d3 == 0 && OnSegment(q1, p1, p2)) return true;
  if (d4 == 0 && OnSegment(q2, p1, p2)) return true;
  return false;
}

bool CrossingInside(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p) {
  bool inside = false;
  for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

double BoundaryDistance(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p) {
  double best = INFINITY;
  for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    best = std::min(best, SegmentDistance(p, polygon[j], polygon[i]));
  }
  return best;
}

}  // namespace

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

double PolygonArea(const std::vector<Eigen::Vector2d>& polygon) {
  double twice = 0;
  for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    twice += Cross(polygon[j], polygon[i]);
  }
  return twice / 2;
}

bool PolygonSelfIntersects(const std::vector<Eigen::Vector2d>& polygon) {
  const size_t n = polygon.size();
  if (n < 3) return false;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a1 = polygon[i];
    const Eigen::Vector2d& a2 = polygon[(i + 1) % n];
    if ((a2 - a1).norm() < kPolygonEps) return true;  // repeated point
    for (size_t j = i + 1; j < n; ++j) {
      if (j == i + 1 || (i == 0 && j == n - 1)) continue;  // adjacent edges share a vertex
      if (SegmentsIntersect(a1, a2, polygon[j], polygon[(j + 1) % n])) return true;
    }
  }
  // Adjacent edges folding back onto each other (a spike) also overlap.
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& prev = polygon[(i + n - 1) % n];
    const Eigen::Vector2d& cur = polygon[i];
    const Eigen::Vector2d& next = polygon[(i + 1) % n];
    const Eigen::Vector2d u = prev - cur, v = next - cur;
    if (std::abs(Cross(u, v)) <= kPolygonEps * u.norm() * v.norm() && u.dot(v) > 0) return true;
  }
  return false;
}

bool PointInPolygon(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& point) {
  if (CrossingInside(polygon, point)) return true;
  return BoundaryDistance(polygon, point) <= kPolygonEps;
}

bool PointStrictlyInPolygon(const std::vector<Eigen::Vector2d>& polygon,
                            const Eigen::Vector2d& point) {
  return CrossingInside(polygon, point) && BoundaryDistance(polygon, point) > kPolygonEps;
}

std::vector<Eigen::Vector2d> TransformPolygon(const Eigen::Affine2d& transform,
                                              const std::vector<Eigen::Vector2d>& polygon) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(polygon.size());
  for (const auto& p : polygon) out.push_back(transform * p);
  return out;
}

bool PolygonIntersectsRect(const std::vector<Eigen::Vector2d>& polygon, double x0, double y0,
                           double x1, double y1) {
  const std::vector<Eigen::Vector2d> rect = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  for (const auto& p : polygon) {
    if (p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1) return true;
  }
  for (const auto& c : rect) {
    if (PointInPolygon(polygon, c)) return true;
  }
  for (size_t i = 0; i < polygon.size(); ++i) {
    const auto& a = polygon[i];
    const auto& b = polygon[(i + 1) % polygon.size()];
    for (size_t j = 0; j < 4; ++j) {
      if (SegmentsIntersect(a, b, rect[j], rect[(j + 1) % 4])) return true;
    }
  }
  return false;
}

}  // namespace rayspace::mosaic

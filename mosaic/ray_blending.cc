#include "mosaic/ray_blending.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/error.h"
#include "mosaic/fragment.h"

namespace rayspace::mosaic {
namespace {

// Distances below this (pixels) are "on the exclusive part": rounding of
// coordinates, far below a pixel.
constexpr double kOnBoundaryPx = 1e-9;

// Parameters t in (0,1) along a->b where it crosses the edges of `polygon`.
void AddCrossings(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                  const std::vector<Eigen::Vector2d>& polygon, std::vector<double>* ts) {
  const Eigen::Vector2d r = b - a;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d& q = polygon[i];
    const Eigen::Vector2d s = polygon[(i + 1) % polygon.size()] - q;
    const double denominator = Cross(r, s);
    if (std::abs(denominator) < 1e-300) continue;  // parallel: endpoints split it anyway
    const double t = Cross(q - a, s) / denominator;
    const double u = Cross(q - a, r) / denominator;
    if (t > 0 && t < 1 && u >= 0 && u <= 1) ts->push_back(t);
  }
  // Collinear overlaps: split at the other polygon's vertices lying on a->b.
  const double len2 = r.squaredNorm();
  for (const auto& v : polygon) {
    if (len2 == 0) break;
    const double t = (v - a).dot(r) / len2;
    if (t > 0 && t < 1 && (a + t * r - v).norm() < kOnBoundaryPx) ts->push_back(t);
  }
}

}  // namespace

OverlapGeometry::OverlapGeometry(std::vector<Polygon> polygons)
    : polygons_(std::move(polygons)), exclusive_(polygons_.size()) {
  const size_t n = polygons_.size();
  for (const auto& polygon : polygons_) RAYSPACE_CHECK(polygon.size() >= 3);
  // Bounding boxes to skip far-apart pairs.
  std::vector<Eigen::AlignedBox2d> boxes(n);
  for (size_t f = 0; f < n; ++f) {
    for (const auto& p : polygons_[f]) boxes[f].extend(p);
  }
  // Split every edge of polygon g where the other polygons cross it. A piece
  // belongs to the boundary of E_f if, just beside it on one side, f is the only
  // polygon: test points a tiny step off the piece's midpoint on both sides (this
  // also handles collinear, overlapping edges, where midpoint tests fail).
  for (size_t g = 0; g < n; ++g) {
    const Polygon& pg = polygons_[g];
    const double orientation = PolygonArea(pg) >= 0 ? 1.0 : -1.0;
    for (size_t e = 0; e < pg.size(); ++e) {
      const Eigen::Vector2d a = pg[e], b = pg[(e + 1) % pg.size()];
      if ((b - a).norm() == 0) continue;
      Eigen::AlignedBox2d edge_box;
      edge_box.extend(a);
      edge_box.extend(b);
      std::vector<size_t> near;
      for (size_t h = 0; h < n; ++h) {
        if (h != g && boxes[h].intersects(edge_box)) near.push_back(h);
      }
      std::vector<double> ts = {0.0, 1.0};
      for (size_t h : near) AddCrossings(a, b, polygons_[h], &ts);
      std::sort(ts.begin(), ts.end());
      // Inward unit normal (interior on the left of a->b for positive area).
      const Eigen::Vector2d direction = (b - a).normalized();
      const Eigen::Vector2d inward = orientation * Eigen::Vector2d(-direction.y(), direction.x());
      for (size_t k = 0; k + 1 < ts.size(); ++k) {
        if (ts[k + 1] - ts[k] < 1e-12) continue;
        const Eigen::Vector2d p0 = a + ts[k] * (b - a), p1 = a + ts[k + 1] * (b - a);
        const Eigen::Vector2d mid = (p0 + p1) / 2;
        // Side step: far below a pixel, far above rounding of pixel coordinates.
        const double step = std::min(1e-6 * std::max(1.0, mid.norm() * 1e-3), (p1 - p0).norm() / 4);
        for (const double side : {1.0, -1.0}) {
          const Eigen::Vector2d probe = mid + side * step * inward;
          int owner = side > 0 ? static_cast<int>(g) : -1;
          int count = side > 0 ? 1 : 0;
          for (size_t h : near) {
            if (PointInPolygon(polygons_[h], probe)) {
              owner = static_cast<int>(h);
              ++count;
            }
          }
          if (count == 1) exclusive_[owner].push_back({p0, p1});
        }
      }
    }
  }
}

double OverlapGeometry::DistanceToExclusive(size_t f, const Eigen::Vector2d& p) const {
  RAYSPACE_CHECK(f < exclusive_.size());
  double best = std::numeric_limits<double>::infinity();
  for (const auto& segment : exclusive_[f]) {
    best = std::min(best, SegmentDistance(p, segment.a, segment.b));
  }
  return best;
}

std::vector<double> BlendWeights(std::span<const double> distances) {
  std::vector<double> weights(distances.size(), 0.0);
  if (distances.empty()) return weights;
  // A fragment whose exclusive part touches the point takes it (the first such).
  for (size_t i = 0; i < distances.size(); ++i) {
    if (distances[i] <= kOnBoundaryPx) {
      weights[i] = 1.0;
      return weights;
    }
  }
  double sum = 0;
  for (size_t i = 0; i < distances.size(); ++i) {
    if (std::isfinite(distances[i])) {
      weights[i] = 1.0 / distances[i];
      sum += weights[i];
    }
  }
  if (sum == 0) {
    std::fill(weights.begin(), weights.end(), 1.0 / static_cast<double>(distances.size()));
    return weights;
  }
  for (double& w : weights) w /= sum;
  return weights;
}

}  // namespace rayspace::mosaic

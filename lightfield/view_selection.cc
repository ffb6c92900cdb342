// Unstructured lumigraph view choice and weights for one ray (light_field.h,
// steps 2 to 5): the candidate views ranked by their angle at the scene point on
// the proxy (the plane, the views' depth maps or, for a ray that meets no surface,
// the point at infinity), the k best weighed, and their colours blended.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "glc/plane.h"
#include "lightfield/depth_intersection.h"
#include "lightfield/light_field_impl.h"

namespace rayspace::lightfield {
namespace {

// Views after the first with a valid hit search only t in [1 -+ kHitWindow] t_first.
constexpr double kHitWindow = 0.05;
// Views whose depth surfaces a ray is intersected with, at most.
constexpr size_t kMaxIntersections = 16;

}  // namespace

LightField::Impl::Fallback LightField::Impl::Select(const glc::Ray& ray, Pinned& pinned,
                                                    std::vector<Candidate>& chosen,
                                                    std::vector<double>& weights) const {
  chosen.clear();
  weights.clear();
  const std::span<const int> scratch = footprints.Candidates(ray);
  const Eigen::Vector3d d = ray.direction;
  if (!(d.squaredNorm() > 0) || !d.allFinite() || !ray.origin.allFinite()) return Fallback::kNone;
  Fallback fallback = Fallback::kNone;

  // Small (the candidates of one grid cell); reused from ray to ray of a thread
  // (an allocation per ray cost more than the plane proxy's projection).
  thread_local std::vector<Candidate> ranked;
  ranked.clear();
  if (options.proxy == DepthProxy::kPlane) {
    RankOnPlane(ray, scratch, ranked);
  } else {
    // Pre-rank by the angle at a reference point (the plane point, or a point
    // at the views' typical distance for rays that miss the plane), then
    // intersect the best few views' depth surfaces.
    const double t_plane = glc::PlaneRayParameter(options.plane, ray.origin, d);
    const Eigen::Vector3d reference = t_plane > 0
                                          ? Eigen::Vector3d(ray.origin + t_plane * d)
                                          : Eigen::Vector3d(ray.origin + d.normalized() * 100.0);
    thread_local std::vector<std::pair<double, int>> order;  // reused, like `ranked`
    order.clear();
    for (int v : scratch) {
      const ViewGeometry& g = geometry[v];
      if (!((g.cam_from_world * (reference - g.center)).z() > 0)) continue;
      order.emplace_back(AngleBetween(d, reference - g.center), v);
    }
    std::sort(order.begin(), order.end());
    if (consensus) {
      RankByConsensus(ray, order, pinned, ranked);
    } else {
      RankOnNearestHit(ray, order, pinned, ranked);
    }
    if (ranked.empty() && options.plane_fallback) {
      RankOnPlane(ray, scratch, ranked);
      if (!ranked.empty()) fallback = Fallback::kPlane;
    }
    if (ranked.empty()) {
      RankAtInfinity(ray, pinned, ranked);
      if (!ranked.empty()) fallback = Fallback::kInfinity;
    }
  }
  Weigh(ranked, chosen, weights);
  return fallback;
}

void LightField::Impl::RankOnNearestHit(const glc::Ray& ray,
                                        std::span<const std::pair<double, int>> order,
                                        Pinned& pinned, std::vector<Candidate>& ranked) const {
  const Eigen::Vector3d& d = ray.direction;
  const int k = options.views;
  // Intersect in order of the pre-rank: at least the best k + 2; more (up to
  // kMaxIntersections) while fewer than k + 1 views have a valid hit, so that
  // a point hidden from the nearest views is still found in farther ones.
  const size_t wanted_hits = static_cast<size_t>(k) + 1;
  double t_first = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < order.size() && i < kMaxIntersections; ++i) {
    if (i >= static_cast<size_t>(k) + 2 && ranked.size() >= wanted_hits) break;
    const int v = order[i].second;
    double t;
    Eigen::Vector2d px;
    // After the first valid hit, the other views only search a window of
    // +-kHitWindow around it (the best view sees along nearly the same ray, so
    // a nearer surface would have been its hit): a short epipolar march.
    const bool have_hit = std::isfinite(t_first);
    const double t_min = have_hit ? (1 - kHitWindow) * t_first : 0.0;
    const double t_max =
        have_hit ? (1 + kHitWindow) * t_first : std::numeric_limits<double>::infinity();
    if (!IntersectDepth(ray, geometry[v], cache.Get(pinned, 2 * v + 1), t_min, t_max, &t, &px))
      continue;
    const Eigen::Vector3d p = ray.origin + t * d;
    ranked.push_back({v, AngleBetween(d, p - geometry[v].center), t, px});
    t_first = std::min(t_first, t);
  }
  // Keep the views that see the ray's first surface: a farther hit means that
  // view sees past an occluder that the ray meets (1% of the view distance).
  const Eigen::Vector3d p_first = ray.origin + t_first * d;
  std::erase_if(ranked, [&](const Candidate& c) {
    const double tolerance = 0.01 * (p_first - geometry[c.view].center).norm();
    return (c.t - t_first) * d.norm() > tolerance;
  });
}

// Estimated maps are wrong in places (periodic texture along the epipolar lines
// matches one period off; a hole filled from the wrong rim), and a wrong hit in
// the best view would otherwise decide the ray alone (the nearest-hit rule also
// confines the other views to a window around it). Here each of the first
// consensus_views views with a hit marches the ray's whole range; a hit's
// support is the number of these hits within consensus_tolerance of its own
// view's distance from it (itself included). The hit with the most support
// wins (ties: the earlier in the pre-rank), and the views whose hits agree with
// it are ranked. Occlusion is left to the majority: a view that sees past an
// occluder, or is blocked by one the ray misses, is outvoted. The marching stops
// early once the leader cannot be overtaken (4 agreeing hits of 6, say): the
// views left out would at most have joined its group (demo: the same bands to
// 0.001 dB, a quarter less render time).
void LightField::Impl::RankByConsensus(const glc::Ray& ray,
                                       std::span<const std::pair<double, int>> order,
                                       Pinned& pinned, std::vector<Candidate>& ranked) const {
  const Eigen::Vector3d& d = ray.direction;
  const size_t wanted = static_cast<size_t>(options.consensus_views);
  thread_local std::vector<Candidate> hits;  // reused from ray to ray, like Select's
  hits.clear();
  auto agrees = [&](const Candidate& other, const Candidate& hit) {
    const Eigen::Vector3d p = ray.origin + hit.t * d;
    return std::abs(other.t - hit.t) * d.norm() <=
           options.consensus_tolerance * (p - geometry[hit.view].center).norm();
  };
  auto support_of = [&](const Candidate& hit) {
    return static_cast<size_t>(std::count_if(
        hits.begin(), hits.end(), [&](const Candidate& other) { return agrees(other, hit); }));
  };
  for (size_t i = 0; i < order.size() && i < kMaxIntersections && hits.size() < wanted; ++i) {
    const int v = order[i].second;
    double t;
    Eigen::Vector2d px;
    if (!IntersectDepth(ray, geometry[v], cache.Get(pinned, 2 * v + 1), 0.0,
                        std::numeric_limits<double>::infinity(), &t, &px)) {
      continue;
    }
    const Eigen::Vector3d p = ray.origin + t * d;
    hits.push_back({v, AngleBetween(d, p - geometry[v].center), t, px});
    // Decided: the views still to march could not give any other hit as much
    // support, even if they all agreed with it and none with the leader.
    if (hits.size() >= 3 && hits.size() < wanted) {
      size_t top = 0;
      for (const Candidate& hit : hits) top = std::max(top, support_of(hit));
      if (top > hits.size() - top + (wanted - hits.size())) break;
    }
  }
  const Candidate* best = nullptr;
  size_t best_support = 0;
  for (const Candidate& hit : hits) {
    const size_t support = support_of(hit);
    if (support > best_support) {
      best_support = support;
      best = &hit;
    }
  }
  if (best == nullptr) return;
  for (const Candidate& hit : hits) {
    if (agrees(hit, *best)) ranked.push_back(hit);
  }
}

void LightField::Impl::RankOnPlane(const glc::Ray& ray, std::span<const int> candidates,
                                   std::vector<Candidate>& ranked) const {
  const Eigen::Vector3d& d = ray.direction;
  const double t_plane = glc::PlaneRayParameter(options.plane, ray.origin, d);
  if (!(t_plane > 0)) return;
  const Eigen::Vector3d p_plane = ray.origin + t_plane * d;
  for (int v : candidates) {
    const ViewGeometry& g = geometry[v];
    const Eigen::Vector3d pc = g.cam_from_world * (p_plane - g.center);
    if (!(pc.z() > 0)) continue;
    const Eigen::Vector2d px = CamToPixel(g, pc);
    if (!InsideImage(g, px)) continue;
    ranked.push_back({v, AngleBetween(d, p_plane - g.center), t_plane, px});
  }
}

// A ray that meets no surface sees what lies at infinity in its direction d. In
// view v that point is at the pixel K R_v d (camera-frame z > 0, inside the
// image), and the view's colour there is a sample of it only if the view itself
// saw nothing there: its exact depth map is 0 (no surface) over the bilinear
// footprint and one pixel around it (the sources are supersampled and their depth
// comes from the pixel-centre ray, so a pixel next to a surface may hold part of
// its colour). Estimated maps are left out: their 0 is "unknown", not "nothing".
// Ranking: every view sees a point at infinity along d itself, so the ULR angle
// is 0 for all of them; at a reference point X far along the ray it is
// delta_v / |X - C_v| -> delta_v / |X|, with delta_v the distance of the view's
// centre from the ray's line (the view nearest the line sees the least parallax
// of whatever is nearer than infinity). So views rank by delta_v (ties: lower
// index), the first valid k + 1 of at most kMaxInfinityViews tried are kept, and
// Weigh gets delta_v / view_spread as the angle: the ULR weights' ratios do not
// depend on the length unit, which only puts delta on the scale of Weigh's
// angle floor and margin. t = 0: no finite scene point.
void LightField::Impl::RankAtInfinity(const glc::Ray& ray, Pinned& pinned,
                                      std::vector<Candidate>& ranked) const {
  if (exact_depth_views.empty()) return;
  const Eigen::Vector3d d = ray.direction.normalized();
  struct Seen {
    double offset;
    int view;
    Eigen::Vector2d pixel;
  };
  thread_local std::vector<Seen> order;  // reused from ray to ray, like Select's
  order.clear();
  for (int v : exact_depth_views) {
    const ViewGeometry& g = geometry[v];
    const Eigen::Vector3d direction_in_cam = g.cam_from_world * d;
    if (!(direction_in_cam.z() > 0)) continue;
    const Eigen::Vector2d px = CamToPixel(g, direction_in_cam);
    if (!InsideImage(g, px)) continue;
    order.push_back({(g.center - ray.origin).cross(d).norm(), v, px});
  }
  std::sort(order.begin(), order.end(), [](const Seen& a, const Seen& b) {
    return a.offset < b.offset || (a.offset == b.offset && a.view < b.view);
  });
  // As many views as the depth intersection tries at most.
  constexpr size_t kMaxInfinityViews = 16;
  const size_t wanted = static_cast<size_t>(options.views) + 1;
  for (size_t i = 0; i < order.size() && i < kMaxInfinityViews && ranked.size() < wanted; ++i) {
    const Seen& seen = order[i];
    if (!NothingAround(cache.Get(pinned, 2 * seen.view + 1), seen.pixel.x(), seen.pixel.y()))
      continue;
    ranked.push_back({seen.view, seen.offset / view_spread, 0.0, seen.pixel});
  }
}

void LightField::Impl::Weigh(std::vector<Candidate>& ranked, std::vector<Candidate>& chosen,
                             std::vector<double>& weights) const {
  chosen.clear();
  weights.clear();
  const int k = options.views;
  if (ranked.empty()) return;
  const size_t m = std::min(ranked.size(), static_cast<size_t>(k) + 1);
  std::partial_sort(ranked.begin(), ranked.begin() + m, ranked.end(),
                    [](const Candidate& x, const Candidate& y) {
                      return x.angle < y.angle || (x.angle == y.angle && x.view < y.view);
                    });
  const size_t used = std::min(ranked.size(), static_cast<size_t>(k));
  // ULR weights: zero at the (k+1)-th angle so a view fades out smoothly as it
  // leaves the k best.
  const double threshold =
      ranked.size() > used ? ranked[used].angle : 1.5 * ranked[used - 1].angle + 1e-4;
  double sum = 0;
  for (size_t i = 0; i < used; ++i) {
    const double r = std::max(0.0, 1 - ranked[i].angle / std::max(threshold, 1e-12));
    const double w = r / std::max(ranked[i].angle, 1e-6);
    chosen.push_back(ranked[i]);
    weights.push_back(w);
    sum += w;
  }
  if (!(sum > 0)) {  // all at the threshold (equal angles): equal weights
    std::fill(weights.begin(), weights.end(), 1.0);
    sum = static_cast<double>(weights.size());
  }
  for (double& w : weights) w /= sum;
}

scene::RaySample LightField::Impl::Blend(Pinned& pinned, const std::vector<Candidate>& chosen,
                                         const std::vector<double>& weights) const {
  scene::RaySample sample;
  if (chosen.empty()) return sample;
  Eigen::Vector3f rgb = Eigen::Vector3f::Zero();
  double t = 0;
  for (size_t i = 0; i < chosen.size(); ++i) {
    const Block& image = cache.Get(pinned, 2 * chosen[i].view);
    rgb += static_cast<float>(weights[i]) *
           SourceRgb(image, options.interpolation, chosen[i].pixel.x(), chosen[i].pixel.y());
    t += weights[i] * chosen[i].t;
  }
  sample.rgb = rgb.cwiseMax(0.0f).cwiseMin(1.0f);
  sample.alpha = 1;
  sample.depth = static_cast<float>(t);
  return sample;
}

}  // namespace rayspace::lightfield

#include "lightfield/light_field.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "base/error.h"
#include "glc/plane.h"
#include "io/image_io.h"
#include "lightfield/depth_intersection.h"
#include "lightfield/footprints.h"
#include "lightfield/image_cache.h"
#include "lightfield/view_geometry.h"
#include "render/source_image.h"

namespace rayspace::lightfield {
namespace {

// Views after the first with a valid hit search only t in [1 -+ kHitWindow] t_first.
constexpr double kHitWindow = 0.05;

// InputError unless the options and the sequence's views are as LightField's
// constructor documents (image headers are read to check their sizes).
void Validate(const calib::Sequence& sequence, const LightFieldOptions& options) {
  if (options.views < 1) {
    throw InputError("light field: views: expected 1 or more, got " +
                     std::to_string(options.views));
  }
  if (options.cache_bytes == 0) throw InputError("light field: cache_bytes: expected > 0");
  if (!options.plane.point.allFinite() || !options.plane.normal.allFinite()) {
    throw InputError("light field: plane: expected finite numbers");
  }
  if (!(options.plane.normal.norm() > 1e-12))
    throw InputError("light field: plane.normal: zero vector");
  if (sequence.views.empty()) throw InputError("light field: sequence has no views");
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    const calib::View& view = sequence.views[i];
    const std::string where = "views[" + std::to_string(i) + "]";
    if (view.image.empty()) throw InputError("light field: " + where + ".image: missing");
    if (options.proxy == DepthProxy::kDepthMaps && !view.depth) {
      throw InputError("light field: " + where +
                       ".depth: missing (the depth-map proxy needs a depth map for every view)");
    }
    calib::ValidateCamera(view.camera, "light field: " + where);
    const io::ImageHeader header = io::ReadImageHeader(view.image);
    if (header.width != view.camera.width || header.height != view.camera.height) {
      throw InputError(view.image.string() + ": image is " + std::to_string(header.width) + "x" +
                       std::to_string(header.height) + ", " + where + " camera is " +
                       std::to_string(view.camera.width) + "x" +
                       std::to_string(view.camera.height));
    }
  }
}

}  // namespace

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

  // --- View selection ---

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

  // --- Batch statistics ---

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
  mutable std::atomic<int64_t> plane_fallbacks{0}, infinity_rays{0}, unseen_rays{0};

  // --- The plane proxy along SampleSpans' runs ---

  // Rays of consecutive spans along one sub-row, and their x.
  struct Segment {
    std::vector<glc::Ray> rays;
    std::vector<double> x;
  };
  // The plane proxy along a segment (see SampleSpans).
  void PlaneSegment(const Segment& segment, Pinned& pinned, std::span<scene::RaySample> out) const;
  // The plane proxy over a whole mesh triangle (see SampleSpans): the views its
  // three vertices blend, if they agree, with their weights as linear functions
  // of the output pixel (barycentric interpolation of the vertices' weights).
  static constexpr size_t kMaxTriangleViews = 8;
  // Functions of the offset (dx, dy) of an output pixel from the triangle's
  // first vertex: affine {c, c_x, c_y} and quadratic {c, c_x, c_y, c_xx, c_xy, c_yy}.
  using Affine2 = std::array<double, 3>;
  using Quadratic2 = std::array<double, 6>;
  struct TrianglePlan {
    bool usable = false;
    size_t count = 0;
    Eigen::Vector2d origin = Eigen::Vector2d::Zero();  // the first vertex
    Affine2 alpha{}, beta{};                           // plane parameter t = alpha / beta
    Quadratic2 e{};                                    // s beta (see PlaneTriangleSpan)
    std::array<int, kMaxTriangleViews> views{};
    std::array<Affine2, kMaxTriangleViews> weight{};                   // interpolated weights
    std::array<std::array<Quadratic2, 3>, kMaxTriangleViews> pixel{};  // U, V, W per view
    std::array<const Block*, kMaxTriangleViews> images{};
  };
  TrianglePlan PlanTriangle(const render::RaySpan& span, Pinned& pinned) const;
  // Select's views (ascending) and weights at a vertex ray, remembered within
  // one SampleSpans call of a thread (triangles share vertices).
  struct VertexViews {
    std::array<double, 6> ray;
    size_t count = 0;
    std::array<std::pair<int, double>, kMaxTriangleViews> views;
  };
  const VertexViews& ViewsAtVertex(const glc::Ray& ray, Pinned& pinned) const;
  static std::vector<VertexViews>& VertexCache();
  // k > 1: the samples of a span without a usable plan (see light_field.cc).
  void PlaneGridSpan(const render::RaySpan& span, Pinned& pinned,
                     std::span<scene::RaySample> out) const;
  // The samples of a span of a usable triangle.
  void PlaneTriangleSpan(const render::RaySpan& span, const TrianglePlan& plan, Pinned& pinned,
                         std::span<scene::RaySample> out) const;
};

LightField::Impl::Impl(const calib::Sequence& sequence_in, const LightFieldOptions& options_in)
    : sequence(sequence_in), options(options_in), cache(sequence, options_in.cache_bytes) {
  options.plane.normal.normalize();
  for (const calib::View& view : sequence.views) geometry.push_back(FlattenCamera(view.camera));
  if (options.proxy == DepthProxy::kDepthMaps) {
    for (size_t i = 0; i < sequence.views.size(); ++i) {
      if (!sequence.views[i].confidence) exact_depth_views.push_back(static_cast<int>(i));
    }
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const ViewGeometry& g : geometry) mean += g.center;
  mean /= static_cast<double>(geometry.size());
  double spread = 0;
  for (const ViewGeometry& g : geometry) spread += (g.center - mean).squaredNorm();
  spread = std::sqrt(spread / static_cast<double>(geometry.size()));
  view_spread = spread > 0 && std::isfinite(spread) ? spread : 1.0;
  footprints = FootprintGrid(sequence, options.plane);
}

void LightField::Impl::CountBatch(std::span<const scene::RaySample> out,
                                  const FallbackCounts& counts) const {
  const auto unseen =
      std::count_if(out.begin(), out.end(), [](const scene::RaySample& s) { return s.alpha == 0; });
  if (unseen > 0) unseen_rays += unseen;
  if (counts.plane > 0) plane_fallbacks += counts.plane;
  if (counts.infinity > 0) infinity_rays += counts.infinity;
}

LightField::LightField(const calib::Sequence& sequence, const LightFieldOptions& options) {
  Validate(sequence, options);
  impl_ = std::make_unique<Impl>(sequence, options);
}

LightField::~LightField() = default;

void LightField::Sample(std::span<const glc::Ray> rays, std::span<scene::RaySample> out) const {
  RAYSPACE_CHECK(rays.size() == out.size(), rays.size() << " rays, " << out.size() << " samples");
  Pinned pinned;
  std::vector<Impl::Candidate> chosen;
  std::vector<double> weights;
  Impl::FallbackCounts fallbacks;
  for (size_t r = 0; r < rays.size(); ++r) {
    fallbacks.Add(impl_->Select(rays[r], pinned, chosen, weights));
    out[r] = impl_->Blend(pinned, chosen, weights);
  }
  impl_->CountBatch(out, fallbacks);
}

void LightField::SampleSpans(std::span<const render::RaySpan> spans,
                             std::span<scene::RaySample> out) const {
  Pinned pinned;
  std::vector<Impl::Candidate> chosen;
  std::vector<double> weights;
  thread_local Impl::Segment segment;
  // The plans of the triangles met in this call (ids name triangles within it).
  thread_local std::vector<Impl::TrianglePlan> plans;
  thread_local std::vector<int> plan_triangle;  // plans[i] is of triangle plan_triangle[i]
  plans.clear();
  plan_triangle.clear();
  impl_->VertexCache().clear();
  size_t offset = 0;
  Impl::FallbackCounts fallbacks;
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
    segment.rays.clear();
    segment.x.clear();
    if (impl_->options.proxy == DepthProxy::kPlane) {
      // Spans of triangles whose vertices agree on their views take the
      // triangle's plan; runs of the others PlaneSegment.
      size_t done = 0, pending_begin = 0;
      auto flush = [&] {
        if (segment.rays.empty()) return;
        impl_->PlaneSegment(segment, pinned,
                            segment_out.subspan(pending_begin, segment.rays.size()));
        segment.rays.clear();
        segment.x.clear();
      };
      for (size_t s = first; s < last; ++s) {
        const render::RaySpan& span = spans[s];
        const Impl::TrianglePlan* plan = nullptr;
        if (span.triangle >= 0) {
          // (Recent triangles first: a tile row meets a few triangles in turn.)
          size_t index = plans.size();
          while (index > 0 && plan_triangle[index - 1] != span.triangle) --index;
          if (index == 0) {
            plans.push_back(impl_->PlanTriangle(span, pinned));
            plan_triangle.push_back(span.triangle);
            index = plans.size();
          }
          plan = &plans[index - 1];
        }
        if (plan != nullptr && plan->usable) {
          flush();
          impl_->PlaneTriangleSpan(span, *plan, pinned, segment_out.subspan(done, span.count));
        } else if (impl_->options.views > 1) {
          impl_->PlaneGridSpan(span, pinned, segment_out.subspan(done, span.count));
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
      continue;
    }
    for (size_t s = first; s < last; ++s) {
      for (int i = 0; i < spans[s].count; ++i) {
        segment.rays.push_back(spans[s].Ray(i));
        segment.x.push_back(spans[s].x + i * spans[s].step);
      }
    }
    for (size_t i = 0; i < count; ++i) {
      fallbacks.Add(impl_->Select(segment.rays[i], pinned, chosen, weights));
      segment_out[i] = impl_->Blend(pinned, chosen, weights);
    }
  }
  RAYSPACE_CHECK(offset == out.size(),
                 "spans hold " << offset << " of " << out.size() << " samples");
  impl_->CountBatch(out, fallbacks);
}

LightField::Impl::Fallback LightField::Impl::Select(const glc::Ray& ray, Pinned& pinned,
                                                    std::vector<Candidate>& chosen,
                                                    std::vector<double>& weights) const {
  chosen.clear();
  weights.clear();
  const int k = options.views;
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
    // Intersect in order of the pre-rank: at least the best k + 2; more (up to
    // kMaxIntersections) while fewer than k + 1 views have a valid hit, so that
    // a point hidden from the nearest views is still found in farther ones.
    std::sort(order.begin(), order.end());
    constexpr size_t kMaxIntersections = 16;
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

std::vector<LightField::Impl::VertexViews>& LightField::Impl::VertexCache() {
  thread_local std::vector<VertexViews> cache;
  return cache;
}

const LightField::Impl::VertexViews& LightField::Impl::ViewsAtVertex(const glc::Ray& ray,
                                                                     Pinned& pinned) const {
  const std::array<double, 6> key = {ray.origin.x(),    ray.origin.y(),    ray.origin.z(),
                                     ray.direction.x(), ray.direction.y(), ray.direction.z()};
  std::vector<VertexViews>& vertex_cache = VertexCache();
  // (The recent entries only: a miss recomputes the same answer.)
  constexpr size_t kSearched = 48;
  const size_t oldest = vertex_cache.size() > kSearched ? vertex_cache.size() - kSearched : 0;
  for (size_t i = vertex_cache.size(); i > oldest; --i) {
    if (vertex_cache[i - 1].ray == key) return vertex_cache[i - 1];
  }
  thread_local std::vector<Candidate> chosen;
  thread_local std::vector<double> weights;
  Select(ray, pinned, chosen, weights);
  VertexViews& entry = vertex_cache.emplace_back();
  entry.ray = key;
  if (chosen.size() > kMaxTriangleViews) return entry;  // count 0: not planned
  entry.count = chosen.size();
  for (size_t j = 0; j < chosen.size(); ++j) entry.views[j] = {chosen[j].view, weights[j]};
  std::sort(entry.views.begin(), entry.views.begin() + entry.count);
  return entry;
}

// A triangle's plan: Select at its three vertex rays. Usable if every vertex
// blends the same views (at most kMaxTriangleViews, none with lens distortion:
// the triangle's projection into the view is then the rational map below).
LightField::Impl::TrianglePlan LightField::Impl::PlanTriangle(const render::RaySpan& span,
                                                              Pinned& pinned) const {
  TrianglePlan plan;
  std::array<std::array<double, kMaxTriangleViews>, 3> vertex_weights{};
  for (int corner = 0; corner < 3; ++corner) {
    const Eigen::Vector3d q(span.corners(0, corner), span.corners(1, corner), 1.0);
    Eigen::Matrix<double, 6, 1> value = span.world_ray * q;
    if (span.denominator != Eigen::RowVector3d(0, 0, 1)) value /= span.denominator.dot(q);
    const VertexViews& at = ViewsAtVertex({value.head<3>(), value.tail<3>()}, pinned);
    if (at.count == 0) return plan;
    if (corner == 0) {
      plan.count = at.count;
      for (size_t j = 0; j < plan.count; ++j) plan.views[j] = at.views[j].first;
    } else if (at.count != plan.count) {
      return plan;
    }
    for (size_t j = 0; j < plan.count; ++j) {
      if (at.views[j].first != plan.views[j]) return plan;
      vertex_weights[corner][j] = at.views[j].second;
    }
  }
  for (size_t j = 0; j < plan.count; ++j) {
    if (geometry[plan.views[j]].distorted) return plan;
  }
  // Barycentric coordinates = B (x, y, 1).
  Eigen::Matrix3d corners;
  corners.topRows<2>() = span.corners;
  corners.row(2).setOnes();
  const double det = corners.determinant();
  if (!(std::abs(det) > 1e-9)) return plan;
  const Eigen::Matrix3d barycentric = corners.inverse();
  plan.origin = span.corners.col(0);
  const Eigen::Vector3d q0(plan.origin.x(), plan.origin.y(), 1.0);
  // An affine function f . q as a function of the offset from the first vertex.
  auto affine = [&](const Eigen::RowVector3d& f) { return Affine2{f.dot(q0), f.x(), f.y()}; };
  // The product of two affine (vector) functions as a quadratic.
  auto product = [](const Affine2& f, const Affine2& g) {
    return Quadratic2{f[0] * g[0], f[0] * g[1] + f[1] * g[0], f[0] * g[2] + f[2] * g[0],
                      f[1] * g[1], f[1] * g[2] + f[2] * g[1], f[2] * g[2]};
  };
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
  plan.e = product(affine(span.denominator), plan.beta);
  for (size_t j = 0; j < plan.count; ++j) {
    const ViewGeometry& g = geometry[plan.views[j]];
    // The camera frame's (P - C) s (b . q), row by row, then K.
    const Eigen::Matrix3d relative = g.cam_from_world * (o_map - g.center * span.denominator);
    const Eigen::Matrix3d direction = g.cam_from_world * d_map;
    std::array<Quadratic2, 3> h;
    for (int r = 0; r < 3; ++r) {
      h[r] = add(product(affine(relative.row(r)), plan.beta),
                 product(plan.alpha, affine(direction.row(r))));
    }
    for (int k = 0; k < 6; ++k) {
      plan.pixel[j][0][k] = g.fx * h[0][k] + g.skew * h[1][k] + g.cx * h[2][k];
      plan.pixel[j][1][k] = g.fy * h[1][k] + g.cy * h[2][k];
      plan.pixel[j][2][k] = h[2][k];
    }
  }
  plan.usable = true;
  return plan;
}

// A usable triangle's span: a view's pixel is a ratio of quadratics in the
// output pixel (PlanTriangle), evaluated per sample by Horner's rule in the
// offset from the span's start (double precision); the weights are the
// vertices' interpolated. A sample that a blended view does not see (or that
// misses the plane) gets Select.
void LightField::Impl::PlaneTriangleSpan(const render::RaySpan& span, const TrianglePlan& plan,
                                         Pinned& pinned, std::span<scene::RaySample> out) const {
  // Along the span's row, in xi = x - (the first vertex's x), whatever sample
  // the span starts at (so that tiles do not change the bits): affine f0 + f1 xi,
  // quadratic f0 + xi (f1 + xi f2).
  const double dy = span.y - plan.origin.y();
  struct Along {
    double f0, f1, f2;
    double At(double xi) const { return f0 + xi * (f1 + xi * f2); }
  };
  auto along_affine = [&](const Affine2& f) { return Along{f[0] + f[2] * dy, f[1], 0}; };
  auto along_quadratic = [&](const Quadratic2& f) {
    return Along{f[0] + f[2] * dy + f[5] * dy * dy, f[1] + f[4] * dy, f[3]};
  };
  const Along alpha = along_affine(plan.alpha), beta = along_affine(plan.beta);
  const Along e = along_quadratic(plan.e);
  const double beta_min = 1e-9 * std::abs(beta.f0);
  struct ViewMap {
    Along u, v, w, weight;
    double x_max, y_max;
    const uint8_t* rgb;
    int width, height;
  };
  std::array<ViewMap, kMaxTriangleViews> maps;
  const size_t m_count = plan.count;
  for (size_t j = 0; j < m_count; ++j) {
    const ViewGeometry& g = geometry[plan.views[j]];
    maps[j] = {along_quadratic(plan.pixel[j][0]),
               along_quadratic(plan.pixel[j][1]),
               along_quadratic(plan.pixel[j][2]),
               m_count == 1 ? Along{1, 0, 0} : along_affine(plan.weight[j]),
               g.width - 0.5,
               g.height - 0.5,
               plan.images[j]->rgb.data(),
               plan.images[j]->width,
               plan.images[j]->height};
  }
  thread_local std::vector<Candidate> chosen;
  thread_local std::vector<double> weights;
  for (int i = 0; i < span.count; ++i) {
    const double xi = (span.x + i * span.step) - plan.origin.x();
    const double b = beta.At(xi);
    const double t = alpha.At(xi) / b;
    const double s = e.At(xi);
    bool seen = t > 0 && std::abs(b) > beta_min;
    alignas(16) float rgb[4] = {0, 0, 0, 0};
    double depth = 0;
    for (size_t j = 0; j < m_count && seen; ++j) {
      const ViewMap& m = maps[j];
      const double w = m.w.At(xi);
      const double inverse = 1 / w;
      const double px = m.u.At(xi) * inverse, py = m.v.At(xi) * inverse;
      seen = w * s > 0 && px >= -0.5 && py >= -0.5 && px <= m.x_max && py <= m.y_max;
      if (!seen) break;
      const double weight = m.weight.At(xi);
      render::AddSampleRgb8(options.interpolation, m.rgb, m.width, m.height, px, py,
                            static_cast<float>(weight), rgb);
      depth += weight * t;
    }
    scene::RaySample& sample = out[i];
    if (!seen) {
      Select(span.Ray(i), pinned, chosen, weights);
      sample = Blend(pinned, chosen, weights);
      continue;
    }
    sample.rgb = Eigen::Vector3f(rgb[0], rgb[1], rgb[2]).cwiseMax(0.0f).cwiseMin(1.0f);
    sample.alpha = 1;
    sample.depth = static_cast<float>(depth);
  }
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

void LightField::SampleView(size_t view_index, std::span<const Eigen::Vector2d> pixels,
                            std::span<scene::RaySample> out) const {
  RAYSPACE_CHECK(view_index < impl_->geometry.size(),
                 "view " << view_index << " of " << impl_->geometry.size());
  RAYSPACE_CHECK(pixels.size() == out.size());
  const BlockPtr block = impl_->cache.Acquire(static_cast<int>(2 * view_index));
  const Block& b = *block;
  const double x_max = b.width - 0.5, y_max = b.height - 0.5;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const double x = pixels[i].x(), y = pixels[i].y();
    scene::RaySample& s = out[i];
    if (!(x >= -0.5 && y >= -0.5 && x <= x_max && y <= y_max)) {
      s = scene::RaySample{};
      continue;
    }
    s.rgb = SourceRgb(b, impl_->options.interpolation, x, y);
    s.alpha = 1;
    s.depth = 0;
  }
}

std::optional<render::PinnedViewImage> LightField::PinViewImage(size_t view_index) const {
  RAYSPACE_CHECK(view_index < impl_->geometry.size(),
                 "view " << view_index << " of " << impl_->geometry.size());
  const BlockPtr block = impl_->cache.Acquire(static_cast<int>(2 * view_index));
  render::PinnedViewImage image;
  image.rgb = block->rgb.data();
  image.width = block->width;
  image.height = block->height;
  image.kernel = impl_->options.interpolation;
  image.hold = block;
  return image;
}

std::vector<LightField::ViewWeight> LightField::SelectViews(const glc::Ray& ray) const {
  Pinned pinned;
  std::vector<Impl::Candidate> chosen;
  std::vector<double> weights;
  impl_->Select(ray, pinned, chosen, weights);
  std::vector<ViewWeight> result;
  for (size_t i = 0; i < chosen.size(); ++i) {
    result.push_back({chosen[i].view, weights[i], chosen[i].angle, chosen[i].t, chosen[i].pixel});
  }
  return result;
}

size_t LightField::ViewCount() const { return impl_->geometry.size(); }
const calib::Sequence& LightField::sequence() const { return impl_->sequence; }
const LightFieldOptions& LightField::options() const { return impl_->options; }

LightFieldStats LightField::Stats() const {
  const ImageCache::CacheStats cache = impl_->cache.Stats();
  return {cache.resident_bytes,
          cache.peak_resident_bytes,
          cache.loads,
          cache.hits,
          impl_->plane_fallbacks.load(),
          impl_->infinity_rays.load(),
          impl_->unseen_rays.load()};
}

}  // namespace rayspace::lightfield

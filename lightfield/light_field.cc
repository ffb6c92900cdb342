#include "lightfield/light_field.h"


#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <list>
#include <mutex>
#include <string>
#include <unordered_map>

#include "base/error.h"
#include "calib/camera.h"
#include "io/image_io.h"

namespace rayspace::lightfield {
namespace {

// A view's geometry, flattened for the inner loops.
struct ViewGeometry {
  Eigen::Matrix3d cam_from_world = Eigen::Matrix3d::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double fx = 1, fy = 1, cx = 0, cy = 0, skew = 0;
  std::array<double, calib::kMaxDistortion> k{};
  bool distorted = false;
  int width = 0, height = 0;
};

// Camera-frame point -> pixel (the calib model, inlined for speed). z > 0.
inline Eigen::Vector2d CamToPixel(const ViewGeometry& g, const Eigen::Vector3d& p) {
  double x = p.x() / p.z(), y = p.y() / p.z();
  if (g.distorted) {
    double xd, yd;
    calib::DistortNormalized(g.k.data(), x, y, &xd, &yd);
    x = xd;
    y = yd;
  }
  return {g.fx * x + g.skew * y + g.cx, g.fy * y + g.cy};
}

inline bool InsideImage(const ViewGeometry& g, const Eigen::Vector2d& px) {
  return px.x() >= -0.5 && px.y() >= -0.5 && px.x() <= g.width - 0.5 &&
         px.y() <= g.height - 0.5;
}

// Angle between two vectors, accurate for small angles.
inline double AngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// A decoded block: one view's colour (8-bit RGB, row-major) or depth (float).
struct Block {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  std::vector<float> depth;
  float depth_min = 0, depth_max = 0;  // over valid (> 0, finite) depths; 0,0 if none
  size_t bytes = 0;
};
using BlockPtr = std::shared_ptr<const Block>;

// Bilinear colour at pixel (x, y) (clamped to the border pixels).
inline Eigen::Vector3f BilinearRgb(const Block& b, double x, double y) {
  return render::BilinearRgb8(b.rgb.data(), b.width, b.height, x, y);
}

// Depth cells whose 4 samples differ by more than this fraction of the nearest
// are depth discontinuities (object edges): bilinear interpolation there would
// invent "curtain" surfaces. 3% keeps facades seen more than ~4 degrees off
// grazing continuous (their per-pixel depth step is < 2% at 50 m and f = 550 px).
constexpr float kDiscontinuity = 0.03f;

// Views after the first with a valid hit search only t in [1 -+ kHitWindow] t_first.
constexpr double kHitWindow = 0.05;

// Depth of the view's surface at pixel (x, y): bilinear inside a continuous cell
// with 4 valid samples, nearest sample otherwise; +inf where there is no surface
// (0 = miss) or outside the image.
inline float SurfaceDepth(const Block& b, double x, double y) {
  if (x < -0.5 || y < -0.5 || x > b.width - 0.5 || y > b.height - 0.5) {
    return std::numeric_limits<float>::infinity();
  }
  const double xc = std::clamp(x, 0.0, static_cast<double>(b.width - 1));
  const double yc = std::clamp(y, 0.0, static_cast<double>(b.height - 1));
  const int x0 = std::min(static_cast<int>(xc), std::max(b.width - 2, 0));
  const int y0 = std::min(static_cast<int>(yc), std::max(b.height - 2, 0));
  const int x1 = std::min(x0 + 1, b.width - 1), y1 = std::min(y0 + 1, b.height - 1);
  const float d00 = b.depth[static_cast<size_t>(y0) * b.width + x0];
  const float d10 = b.depth[static_cast<size_t>(y0) * b.width + x1];
  const float d01 = b.depth[static_cast<size_t>(y1) * b.width + x0];
  const float d11 = b.depth[static_cast<size_t>(y1) * b.width + x1];
  const float ax = static_cast<float>(xc - x0), ay = static_cast<float>(yc - y0);
  const float lo = std::min(std::min(d00, d10), std::min(d01, d11));
  const float hi = std::max(std::max(d00, d10), std::max(d01, d11));
  if (lo > 0 && hi - lo <= kDiscontinuity * lo) {
    return (1 - ay) * ((1 - ax) * d00 + ax * d10) + ay * ((1 - ax) * d01 + ax * d11);
  }
  const float nearest = ay < 0.5f ? (ax < 0.5f ? d00 : d10) : (ax < 0.5f ? d01 : d11);
  return nearest > 0 ? nearest : std::numeric_limits<float>::infinity();
}

// Per-call set of pinned blocks (few views per coherent batch: linear search).
struct Pinned {
  std::vector<std::pair<int, BlockPtr>> blocks;
};

}  // namespace

struct LightField::Impl {
  calib::Sequence sequence;
  LightFieldOptions options;
  std::vector<ViewGeometry> geometry;

  // Candidate pre-selection: views' footprints on z = plane_z in a bucket grid.
  Eigen::Vector2d grid_min = Eigen::Vector2d::Zero();
  double grid_cell = 1;
  int grid_nx = 0, grid_ny = 0;
  std::vector<std::vector<int>> grid;  // grid_ny * grid_nx cells of view indices
  std::vector<int> unbounded;          // views whose footprint is unbounded
  std::vector<int> all_views;

  // Block cache (key = 2 * view + 0 colour / 1 depth).
  mutable std::mutex mutex;
  mutable std::list<int> lru;  // front = most recent
  struct Entry {
    BlockPtr block;
    std::list<int>::iterator position;
  };
  mutable std::unordered_map<int, Entry> entries;
  mutable std::vector<std::unique_ptr<std::mutex>> load_mutex;  // per key
  mutable size_t resident = 0, peak = 0;
  mutable int64_t loads = 0, hits = 0;

  BlockPtr Load(int key) const;
  BlockPtr Acquire(int key) const;
  const Block& Get(Pinned& pinned, int key) const {
    for (const auto& [k, b] : pinned.blocks) {
      if (k == key) return *b;
    }
    pinned.blocks.emplace_back(key, Acquire(key));
    return *pinned.blocks.back().second;
  }

  void BuildFootprints();
  void Candidates(const glc::Ray& ray, std::vector<int>& out) const;

  // One view's sample for a ray: scene point, angle, colour source pixel.
  struct Candidate {
    int view = -1;
    double angle = 0;
    double t = 0;            // ray parameter of the scene point
    Eigen::Vector2d pixel;   // in the view
  };
  void Select(const glc::Ray& ray, Pinned& pinned, std::vector<int>& scratch,
              std::vector<Candidate>& chosen, std::vector<double>& weights) const;
  bool IntersectDepth(const glc::Ray& ray, int view, const Block& depth, double t_min,
                      double t_max, double* t, Eigen::Vector2d* pixel) const;
};

BlockPtr LightField::Impl::Load(int key) const {
  const int view = key / 2;
  const bool is_depth = key % 2 == 1;
  const calib::View& v = sequence.views[view];
  const std::filesystem::path& path = is_depth ? *v.depth : v.image;
  const std::string field =
      "views[" + std::to_string(view) + "]." + (is_depth ? "depth" : "image");
  // Each load decodes the whole file through its own OIIO::ImageInput (io::ReadImage):
  // no cache object is shared between threads or outlives a LightField, and the
  // error names OpenImageIO's reason.
  cv::Mat image;
  try {
    image = io::ReadImage(path, is_depth ? io::PixelType::kFloat : io::PixelType::kUint8);
  } catch (const InputError& error) {
    throw InputError(std::string(error.what()) + " (" + field + ")");
  }
  if (image.cols != v.camera.width || image.rows != v.camera.height) {
    throw InputError(path.string() + ": image is " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + ", camera of " + field + " is " +
                     std::to_string(v.camera.width) + "x" + std::to_string(v.camera.height));
  }
  auto block = std::make_shared<Block>();
  block->width = image.cols;
  block->height = image.rows;
  const size_t pixels = static_cast<size_t>(image.cols) * image.rows;
  const int channels = image.channels();
  if (is_depth) {
    // The first channel is the depth; non-positive and non-finite values are unknown.
    block->depth.resize(pixels);
    const float* source = image.ptr<float>();
    float lo = std::numeric_limits<float>::infinity(), hi = 0;
    for (size_t i = 0; i < pixels; ++i) {
      float d = source[i * channels];
      if (!(d > 0) || !std::isfinite(d)) d = 0;
      block->depth[i] = d;
      if (d == 0) continue;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    block->depth_min = hi > 0 ? lo : 0;
    block->depth_max = hi;
    block->bytes = pixels * sizeof(float);
  } else {
    // RGB from the first three channels; grey (or grey + alpha) is replicated.
    block->rgb.resize(pixels * 3);
    const uint8_t* source = image.ptr<uint8_t>();
    for (size_t i = 0; i < pixels; ++i) {
      for (int c = 0; c < 3; ++c) {
        block->rgb[3 * i + c] = source[i * channels + (channels >= 3 ? c : 0)];
      }
    }
    block->bytes = pixels * 3;
  }
  return block;
}

BlockPtr LightField::Impl::Acquire(int key) const {
  // A resident block, marked most recently used; null if not resident.
  const auto find_resident = [&]() -> BlockPtr {
    std::lock_guard lock(mutex);
    auto it = entries.find(key);
    if (it == entries.end()) return nullptr;
    lru.splice(lru.begin(), lru, it->second.position);
    ++hits;
    return it->second.block;
  };
  if (BlockPtr block = find_resident()) return block;
  // Decode outside the cache lock; one loader per key (check again under it:
  // another thread may have loaded the block meanwhile).
  std::lock_guard load_lock(*load_mutex[key]);
  if (BlockPtr block = find_resident()) return block;
  BlockPtr block = Load(key);
  std::lock_guard lock(mutex);
  ++loads;
  lru.push_front(key);
  entries[key] = Entry{block, lru.begin()};
  resident += block->bytes;
  // Evict least recently used blocks that nobody is using (use_count 1 = only
  // the cache holds it) until within budget.
  for (auto it = std::prev(lru.end()); resident > options.cache_bytes;) {
    const bool at_front = it == lru.begin();
    auto entry = entries.find(*it);
    auto previous = at_front ? it : std::prev(it);
    if (entry->second.block.use_count() == 1 && entry->second.block != block) {
      resident -= entry->second.block->bytes;
      entries.erase(entry);
      lru.erase(it);
    }
    if (at_front) break;
    it = previous;
  }
  peak = std::max(peak, resident);
  return block;
}

void LightField::Impl::BuildFootprints() {
  // Footprint of each view on z = plane_z from rays through its border (8 per
  // edge, so distortion is followed), widened by 10% (scene points above the
  // plane are seen near the footprint's edge).
  std::vector<Eigen::AlignedBox2d> boxes(geometry.size());
  Eigen::AlignedBox2d all;
  for (size_t i = 0; i < geometry.size(); ++i) {
    const calib::Camera& camera = sequence.views[i].camera;
    bool bounded = true;
    Eigen::AlignedBox2d box;
    constexpr int kPerEdge = 8;
    for (int e = 0; e < 4 * kPerEdge && bounded; ++e) {
      const double s = static_cast<double>(e % kPerEdge) / kPerEdge;
      const double w = camera.width - 0.5, h = camera.height - 0.5;
      Eigen::Vector2d px;
      switch (e / kPerEdge) {
        case 0: px = {-0.5 + s * (w + 0.5), -0.5}; break;
        case 1: px = {w, -0.5 + s * (h + 0.5)}; break;
        case 2: px = {w - s * (w + 0.5), h}; break;
        default: px = {-0.5, h - s * (h + 0.5)}; break;
      }
      const auto ray = calib::TryPixelToRay(camera, px);
      if (!ray || std::abs(ray->direction.z()) < 1e-9) {
        bounded = false;
        break;
      }
      const double t = (options.plane_z - ray->origin.z()) / ray->direction.z();
      // Rays nearly along the plane reach absurdly far: treat as unbounded.
      const double height = std::abs(options.plane_z - ray->origin.z());
      if (!(t > 0) || t * ray->direction.norm() > 20 * std::max(height, 1e-9)) {
        bounded = false;
        break;
      }
      box.extend((ray->origin + t * ray->direction).head<2>());
    }
    if (!bounded) {
      unbounded.push_back(static_cast<int>(i));
      continue;
    }
    const Eigen::Vector2d margin = 0.1 * box.sizes();
    box.extend(box.min() - margin);
    box.extend(box.max() + margin);
    boxes[i] = box;
    all.extend(box);
  }
  if (all.isEmpty()) return;
  const Eigen::Vector2d size = all.sizes().cwiseMax(1e-9);
  constexpr int kGridCells = 64;  // per axis at most
  grid_cell = std::max(size.x(), size.y()) / kGridCells;
  grid_min = all.min();
  grid_nx = std::max(1, static_cast<int>(std::ceil(size.x() / grid_cell)));
  grid_ny = std::max(1, static_cast<int>(std::ceil(size.y() / grid_cell)));
  grid.assign(static_cast<size_t>(grid_nx) * grid_ny, {});
  for (size_t i = 0; i < boxes.size(); ++i) {
    if (boxes[i].isEmpty()) continue;
    const int x0 = std::clamp(static_cast<int>((boxes[i].min().x() - grid_min.x()) / grid_cell), 0, grid_nx - 1);
    const int x1 = std::clamp(static_cast<int>((boxes[i].max().x() - grid_min.x()) / grid_cell), 0, grid_nx - 1);
    const int y0 = std::clamp(static_cast<int>((boxes[i].min().y() - grid_min.y()) / grid_cell), 0, grid_ny - 1);
    const int y1 = std::clamp(static_cast<int>((boxes[i].max().y() - grid_min.y()) / grid_cell), 0, grid_ny - 1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) grid[static_cast<size_t>(y) * grid_nx + x].push_back(static_cast<int>(i));
    }
  }
}

void LightField::Impl::Candidates(const glc::Ray& ray, std::vector<int>& out) const {
  out.clear();
  const double dz = ray.direction.z();
  const double t = std::abs(dz) > 1e-12 ? (options.plane_z - ray.origin.z()) / dz : -1;
  if (!(t > 0) || grid.empty()) {
    out = all_views;
    return;
  }
  const Eigen::Vector2d p = (ray.origin + t * ray.direction).head<2>();
  const double gx = (p.x() - grid_min.x()) / grid_cell, gy = (p.y() - grid_min.y()) / grid_cell;
  if (gx >= 0 && gy >= 0 && gx < grid_nx && gy < grid_ny) {
    const auto& cell = grid[static_cast<size_t>(gy) * grid_nx + static_cast<size_t>(gx)];
    out.insert(out.end(), cell.begin(), cell.end());
  }
  out.insert(out.end(), unbounded.begin(), unbounded.end());
}

bool LightField::Impl::IntersectDepth(const glc::Ray& ray, int view, const Block& depth,
                                      double t_min, double t_max, double* t_hit,
                                      Eigen::Vector2d* pixel_hit) const {
  if (depth.depth_max <= 0) return false;
  const ViewGeometry& g = geometry[view];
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
  const int steps = std::clamp(static_cast<int>(std::ceil((pb - pa).norm())) + 1, 2, 8192);
  const Eigen::Vector3d qa = xa / xa.z(), qb = xb / xb.z();
  const double ia = 1 / xa.z(), ib = 1 / xb.z();
  auto point = [&](double lambda, double* z) {
    const double inv_z = (1 - lambda) * ia + lambda * ib;
    *z = 1 / inv_z;
    return Eigen::Vector3d(((1 - lambda) * qa + lambda * qb) * *z);  // q: x/z, linear in the image
  };
  // f = ray z - surface z: negative in front of the surface.
  auto f = [&](double lambda, Eigen::Vector2d* px, double* z) {
    const Eigen::Vector3d x = point(lambda, z);
    *px = CamToPixel(g, x);
    return *z - SurfaceDepth(depth, px->x(), px->y());
  };
  Eigen::Vector2d px;
  double z;
  double previous_lambda = 0;
  // in_front: the previous step was in front of the view's surface. Behind it
  // (at the start, or after a curtain) the view does not know what the ray
  // meets; we continue to where the ray comes out in front again and take the
  // next crossing (a surface hidden from this view may be missed there; other
  // views that see it report a nearer hit, which wins).
  bool in_front = f(0, &px, &z) < 0;
  for (int i = 1; i <= steps; ++i) {
    const double lambda = static_cast<double>(i) / steps;
    const double fi = f(lambda, &px, &z);
    if (!(fi >= 0)) {  // in front (or no surface: -inf)
      previous_lambda = lambda;
      in_front = true;
      continue;
    }
    if (!in_front) {
      previous_lambda = lambda;
      continue;
    }
    in_front = false;
    // Refine the crossing by bisection (12 halvings of <= 1 pixel).
    double lo = previous_lambda, hi = lambda;
    for (int it = 0; it < 12; ++it) {
      const double mid = 0.5 * (lo + hi);
      (f(mid, &px, &z) >= 0 ? hi : lo) = mid;
    }
    const double residual = f(hi, &px, &z);
    previous_lambda = lambda;
    // A crossing with a jump (the ray passes behind a discontinuity "curtain"
    // at an edge) is not a surface this view sees: march on.
    if (!(std::abs(residual) <= 0.01 * z)) continue;
    if (!InsideImage(g, px)) return false;
    *t_hit = (z - a.z()) / b.z();
    *pixel_hit = px;
    return true;
  }
  return false;
}

void LightField::Impl::Select(const glc::Ray& ray, Pinned& pinned, std::vector<int>& scratch,
                              std::vector<Candidate>& chosen,
                              std::vector<double>& weights) const {
  chosen.clear();
  weights.clear();
  const int k = options.views;
  Candidates(ray, scratch);
  const Eigen::Vector3d d = ray.direction;
  if (!(d.squaredNorm() > 0) || !d.allFinite() || !ray.origin.allFinite()) return;

  // Small (the candidates of one grid cell); reused from ray to ray of a thread
  // (an allocation per ray cost more than the plane proxy's projection).
  thread_local std::vector<Candidate> ranked;
  ranked.clear();
  const double dz = d.z();
  const double t_plane = std::abs(dz) > 1e-12 ? (options.plane_z - ray.origin.z()) / dz : -1;
  const bool hits_plane = t_plane > 0;
  const Eigen::Vector3d p_plane = ray.origin + t_plane * d;

  if (options.proxy == DepthProxy::kPlane) {
    if (!hits_plane) return;
    for (int v : scratch) {
      const ViewGeometry& g = geometry[v];
      const Eigen::Vector3d pc = g.cam_from_world * (p_plane - g.center);
      if (!(pc.z() > 0)) continue;
      const Eigen::Vector2d px = CamToPixel(g, pc);
      if (!InsideImage(g, px)) continue;
      ranked.push_back({v, AngleBetween(d, p_plane - g.center), t_plane, px});
    }
  } else {
    // Pre-rank by the angle at a reference point (the plane point, or a point
    // at the views' typical distance for rays that miss the plane), then
    // intersect the best few views' depth surfaces.
    Eigen::Vector3d reference = p_plane;
    if (!hits_plane) reference = ray.origin + d.normalized() * 100.0;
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
      const double t_max = have_hit ? (1 + kHitWindow) * t_first
                                    : std::numeric_limits<double>::infinity();
      if (!IntersectDepth(ray, v, Get(pinned, 2 * v + 1), t_min, t_max, &t, &px)) continue;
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

LightField::LightField(const calib::Sequence& sequence, const LightFieldOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (options.views < 1) {
    throw InputError("light field: views: expected 1 or more, got " +
                     std::to_string(options.views));
  }
  if (options.cache_bytes == 0) throw InputError("light field: cache_bytes: expected > 0");
  if (!std::isfinite(options.plane_z)) throw InputError("light field: plane_z: expected a finite number");
  if (sequence.views.empty()) throw InputError("light field: sequence has no views");
  impl_->sequence = sequence;
  impl_->options = options;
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
      throw InputError(view.image.string() + ": image is " + std::to_string(header.width) +
                       "x" + std::to_string(header.height) + ", " + where + " camera is " +
                       std::to_string(view.camera.width) + "x" +
                       std::to_string(view.camera.height));
    }
    ViewGeometry g;
    g.cam_from_world = view.camera.world_from_cam.rotation().transpose();
    g.center = calib::CameraCenter(view.camera);
    const calib::Intrinsics& in = view.camera.intrinsics;
    g.fx = in.fx;
    g.fy = in.fy;
    g.cx = in.cx;
    g.cy = in.cy;
    g.skew = in.skew;
    g.k = calib::PaddedDistortion(in.distortion);
    g.distorted = std::any_of(g.k.begin(), g.k.end(), [](double c) { return c != 0; });
    g.width = view.camera.width;
    g.height = view.camera.height;
    impl_->geometry.push_back(g);
    impl_->all_views.push_back(static_cast<int>(i));
  }
  for (size_t i = 0; i < 2 * sequence.views.size(); ++i) {
    impl_->load_mutex.push_back(std::make_unique<std::mutex>());
  }
  impl_->BuildFootprints();
}

LightField::~LightField() = default;

void LightField::Sample(std::span<const glc::Ray> rays, std::span<scene::RaySample> out) const {
  RAYSPACE_CHECK(rays.size() == out.size(), rays.size() << " rays, " << out.size() << " samples");
  Pinned pinned;
  std::vector<int> scratch;
  std::vector<Impl::Candidate> chosen;
  std::vector<double> weights;
  for (size_t r = 0; r < rays.size(); ++r) {
    scene::RaySample& sample = out[r];
    sample = scene::RaySample{};
    impl_->Select(rays[r], pinned, scratch, chosen, weights);
    if (chosen.empty()) continue;
    Eigen::Vector3f rgb = Eigen::Vector3f::Zero();
    double t = 0;
    for (size_t i = 0; i < chosen.size(); ++i) {
      const Block& image = impl_->Get(pinned, 2 * chosen[i].view);
      rgb += static_cast<float>(weights[i]) *
             BilinearRgb(image, chosen[i].pixel.x(), chosen[i].pixel.y());
      t += weights[i] * chosen[i].t;
    }
    sample.rgb = rgb.cwiseMax(0.0f).cwiseMin(1.0f);
    sample.alpha = 1;
    sample.depth = static_cast<float>(t);
  }
}

void LightField::SampleView(size_t view_index, std::span<const Eigen::Vector2d> pixels,
                            std::span<scene::RaySample> out) const {
  RAYSPACE_CHECK(view_index < impl_->geometry.size(),
                 "view " << view_index << " of " << impl_->geometry.size());
  RAYSPACE_CHECK(pixels.size() == out.size());
  const BlockPtr block = impl_->Acquire(static_cast<int>(2 * view_index));
  const Block& b = *block;
  const double x_max = b.width - 0.5, y_max = b.height - 0.5;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const double x = pixels[i].x(), y = pixels[i].y();
    scene::RaySample& s = out[i];
    if (!(x >= -0.5 && y >= -0.5 && x <= x_max && y <= y_max)) {
      s = scene::RaySample{};
      continue;
    }
    s.rgb = BilinearRgb(b, x, y);
    s.alpha = 1;
    s.depth = 0;
  }
}

std::optional<render::PinnedViewImage> LightField::PinViewImage(size_t view_index) const {
  RAYSPACE_CHECK(view_index < impl_->geometry.size(),
                 "view " << view_index << " of " << impl_->geometry.size());
  const BlockPtr block = impl_->Acquire(static_cast<int>(2 * view_index));
  render::PinnedViewImage image;
  image.rgb = block->rgb.data();
  image.width = block->width;
  image.height = block->height;
  image.hold = block;
  return image;
}

std::vector<LightField::ViewWeight> LightField::SelectViews(const glc::Ray& ray) const {
  Pinned pinned;
  std::vector<int> scratch;
  std::vector<Impl::Candidate> chosen;
  std::vector<double> weights;
  impl_->Select(ray, pinned, scratch, chosen, weights);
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
  std::lock_guard lock(impl_->mutex);
  return {impl_->resident, impl_->peak, impl_->loads, impl_->hits};
}

}  // namespace rayspace::lightfield

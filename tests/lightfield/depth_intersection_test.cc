// IntersectDepth against a plain march (one halving at a time, as the file comment
// of light_field.h states it), bit for bit, on random depth maps with depth
// discontinuities and unknown (0) pixels, for rays in front of, across and behind
// the surfaces, with and without a t window and lens distortion.
#include "lightfield/depth_intersection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

namespace rayspace::lightfield {
namespace {

// The plain march of IntersectDepth's header comment: every step and every
// halving evaluated in turn, the residual evaluated again at the end.
bool PlainIntersectDepth(const glc::Ray& ray, const ViewGeometry& g, const Block& depth,
                         double t_min, double t_max, double* t_hit, Eigen::Vector2d* pixel_hit) {
  if (depth.depth_max <= 0) return false;
  const Eigen::Vector3d a = g.cam_from_world * (ray.origin - g.center);
  const Eigen::Vector3d b = g.cam_from_world * ray.direction;
  const double z_lo = 0.99 * depth.depth_min, z_hi = 1.01 * depth.depth_max;
  if (std::abs(b.z()) < 1e-12 * b.norm()) return false;
  double t0 = (z_lo - a.z()) / b.z(), t1 = (z_hi - a.z()) / b.z();
  if (t0 > t1) std::swap(t0, t1);
  t0 = std::max(t0, t_min);
  t1 = std::min(t1, t_max);
  if (!(t1 > t0)) return false;
  const Eigen::Vector3d xa = a + t0 * b, xb = a + t1 * b;
  if (!(xa.z() > 0) || !(xb.z() > 0)) return false;
  const Eigen::Vector2d pa = CamToPixel(g, xa), pb = CamToPixel(g, xb);
  const int steps = MarchSteps(pa, pb);
  const Eigen::Vector3d qa = xa / xa.z(), qb = xb / xb.z();
  const double ia = 1 / xa.z(), ib = 1 / xb.z();
  auto f = [&](double lambda, Eigen::Vector2d* px, double* z) {
    const double inv_z = (1 - lambda) * ia + lambda * ib;
    *z = 1 / inv_z;
    const Eigen::Vector3d x = ((1 - lambda) * qa + lambda * qb) * *z;
    *px = CamToPixel(g, x);
    return *z - SurfaceDepth(depth, px->x(), px->y());
  };
  Eigen::Vector2d px;
  double z;
  double previous_lambda = 0;
  bool in_front = f(0, &px, &z) < 0;
  for (int i = 1; i <= steps; ++i) {
    const double lambda = static_cast<double>(i) / steps;
    const double fi = f(lambda, &px, &z);
    if (!(fi >= 0)) {
      previous_lambda = lambda;
      in_front = true;
      continue;
    }
    if (!in_front) {
      previous_lambda = lambda;
      continue;
    }
    in_front = false;
    double lo = previous_lambda, hi = lambda;
    for (int it = 0; it < 12; ++it) {
      const double mid = 0.5 * (lo + hi);
      (f(mid, &px, &z) >= 0 ? hi : lo) = mid;
    }
    const double residual = f(hi, &px, &z);
    previous_lambda = lambda;
    if (!(std::abs(residual) <= 0.01 * z)) continue;
    if (!InsideImage(g, px)) return false;
    *t_hit = (z - a.z()) / b.z();
    *pixel_hit = px;
    return true;
  }
  return false;
}

// A w x h depth map of piecewise-smooth patches (a tilted plane per patch, so
// patch borders are discontinuities) over [near, far], with unknown (0) pixels:
// isolated ones and whole holes.
Block RandomDepthMap(std::mt19937& rng, int w, int h, double near, double far) {
  std::uniform_real_distribution<double> unit(0, 1);
  Block b;
  b.width = w;
  b.height = h;
  b.depth.resize(static_cast<size_t>(w) * h);
  constexpr int kPatch = 12;
  const int patches_x = (w + kPatch - 1) / kPatch, patches_y = (h + kPatch - 1) / kPatch;
  std::vector<Eigen::Vector3d> plane(static_cast<size_t>(patches_x) * patches_y);
  for (Eigen::Vector3d& p : plane) {
    p = {near + (far - near) * unit(rng), 0.02 * (unit(rng) - 0.5), 0.02 * (unit(rng) - 0.5)};
  }
  const int hole_x = static_cast<int>(unit(rng) * w), hole_y = static_cast<int>(unit(rng) * h);
  float lo = std::numeric_limits<float>::infinity(), hi = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3d& p = plane[static_cast<size_t>(y / kPatch) * patches_x + x / kPatch];
      float d = static_cast<float>(p.x() * (1 + p.y() * (x % kPatch) + p.z() * (y % kPatch)));
      const bool in_hole = std::abs(x - hole_x) < 6 && std::abs(y - hole_y) < 4;
      if (in_hole || unit(rng) < 0.03) d = 0;
      b.depth[static_cast<size_t>(y) * w + x] = d;
      if (d == 0) continue;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  }
  b.depth_min = hi > 0 ? lo : 0;
  b.depth_max = hi;
  b.bytes = b.depth.size() * sizeof(float);
  return b;
}

ViewGeometry RandomView(std::mt19937& rng, int w, int h, bool distorted) {
  std::uniform_real_distribution<double> unit(0, 1);
  ViewGeometry g;
  g.cam_from_world =
      Eigen::AngleAxisd(0.3 * (unit(rng) - 0.5), Eigen::Vector3d::UnitX()) *
      Eigen::AngleAxisd(0.3 * (unit(rng) - 0.5), Eigen::Vector3d::UnitY()).toRotationMatrix();
  g.center = Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
  g.fx = g.fy = 40 + 30 * unit(rng);
  g.cx = 0.5 * w + 3 * (unit(rng) - 0.5);
  g.cy = 0.5 * h + 3 * (unit(rng) - 0.5);
  g.skew = distorted ? 0.5 : 0;
  if (distorted) {
    g.k[0] = 0.05 * (unit(rng) - 0.5);
    g.k[1] = 0.02 * (unit(rng) - 0.5);
    g.distorted = true;
  }
  g.width = w;
  g.height = h;
  return g;
}

TEST(IntersectDepth, EqualsThePlainMarchBitForBit) {
  std::mt19937 rng(20261222);
  std::uniform_real_distribution<double> unit(0, 1);
  constexpr int kMaps = 24, kRaysPerMap = 400;
  int hits = 0, misses = 0;
  for (int m = 0; m < kMaps; ++m) {
    const int w = 48 + static_cast<int>(40 * unit(rng)), h = 36 + static_cast<int>(30 * unit(rng));
    const Block depth = RandomDepthMap(rng, w, h, 10, 30);
    const ViewGeometry g = RandomView(rng, w, h, m % 3 == 2);
    const Eigen::Matrix3d world_from_cam = g.cam_from_world.transpose();
    for (int r = 0; r < kRaysPerMap; ++r) {
      // Rays from the view's centre (a degenerate epipolar segment), from beside it
      // (a long one) and from between the surfaces, towards a point on or near the
      // depth range in the view's field of view.
      const int kind = r % 3;
      const Eigen::Vector3d target_in_cam((unit(rng) * (w + 8) - 4 - g.cx) / g.fx,
                                          (unit(rng) * (h + 8) - 4 - g.cy) / g.fy, 1);
      const Eigen::Vector3d target =
          g.center + world_from_cam * (target_in_cam * (8 + 26 * unit(rng)));
      Eigen::Vector3d origin_in_cam = Eigen::Vector3d::Zero();
      if (kind == 1) origin_in_cam = Eigen::Vector3d(6 * unit(rng) - 3, 6 * unit(rng) - 3, 0);
      if (kind == 2) origin_in_cam = Eigen::Vector3d(4 * unit(rng) - 2, 4 * unit(rng) - 2, 18);
      glc::Ray ray;
      ray.origin = g.center + world_from_cam * origin_in_cam;
      ray.direction = (target - ray.origin) * (0.5 + unit(rng));
      if (r % 7 == 6) ray.direction = -ray.direction;  // away from the surfaces
      double t_min = 0, t_max = std::numeric_limits<double>::infinity();
      if (r % 4 == 3) {  // a window around a point, as for views after the first hit
        const double t_mid = 0.3 + 0.9 * unit(rng);
        t_min = 0.95 * t_mid;
        t_max = 1.05 * t_mid;
      }
      double t_fast = -1, t_plain = -1;
      Eigen::Vector2d px_fast(-1, -1), px_plain(-1, -1);
      const bool fast = IntersectDepth(ray, g, depth, t_min, t_max, &t_fast, &px_fast);
      const bool plain = PlainIntersectDepth(ray, g, depth, t_min, t_max, &t_plain, &px_plain);
      ASSERT_EQ(fast, plain) << "map " << m << " ray " << r;
      if (!fast) {
        ++misses;
        continue;
      }
      ++hits;
      // Bit-identical, not merely close: the same points are evaluated.
      EXPECT_EQ(t_fast, t_plain) << "map " << m << " ray " << r;
      EXPECT_EQ(px_fast.x(), px_plain.x()) << "map " << m << " ray " << r;
      EXPECT_EQ(px_fast.y(), px_plain.y()) << "map " << m << " ray " << r;
    }
  }
  // Both outcomes are exercised in number (the test could not fail otherwise).
  EXPECT_GT(hits, kMaps * kRaysPerMap / 5);
  EXPECT_GT(misses, kMaps * kRaysPerMap / 10);
}

// SurfaceDepthsClose answers what its two SurfaceDepths would, bit for bit, for
// pairs of points at every distance it distinguishes: the same point, within and
// past 1e-5 pixels, on both sides of a cell's middle and border, near the image
// border and outside it; in interpolating cells, nearest-tap ones and at unknown
// pixels; with tolerances above and below the 2e-6 it may rely on.
TEST(SurfaceDepthsClose, AnswersAsTheTwoSurfaceDepths) {
  std::mt19937 rng(20261224);
  std::uniform_real_distribution<double> unit(0, 1);
  const Block depth = RandomDepthMap(rng, 61, 47, 10, 30);
  const std::vector<double> offsets = {0, 1e-13, 1e-9, 1e-7, 4e-6, 9.9e-6, 2e-5, 1e-3, 0.3};
  const std::vector<double> tolerances = {5e-4, 2e-6, 1e-6, 0};
  int shortcut_close = 0, evaluated = 0, far = 0;
  for (int p = 0; p < 6000; ++p) {
    // A point anywhere in or just outside the map, or at a cell's border or middle.
    double x = unit(rng) * 62 - 1, y = unit(rng) * 48 - 1;
    if (p % 3 == 1) x = std::round(x) + (p % 2 == 0 ? 0.5 : 0.0) - 1e-8 * unit(rng);
    if (p % 5 == 2) y = std::round(y) + 0.5 - 1e-9 * unit(rng);
    const double offset = offsets[static_cast<size_t>(p) % offsets.size()];
    const double angle = 6.283185307179586 * unit(rng);
    const double x1 = x + offset * std::cos(angle), y1 = y + offset * std::sin(angle);
    for (double tolerance : tolerances) {
      const float d0 = SurfaceDepth(depth, x, y);
      const double d = d0;
      const bool expected = std::abs(SurfaceDepth(depth, x1, y1) - d) <= tolerance * d;
      float got_depth = -1;
      const bool got = SurfaceDepthsClose(depth, x, y, x1, y1, tolerance, &got_depth);
      ASSERT_EQ(got, expected) << x << " " << y << " -> " << x1 << " " << y1 << " tol "
                               << tolerance;
      ASSERT_TRUE(got_depth == d0 || (std::isnan(got_depth) && std::isnan(d0)));
      if (offset > 1e-5) {
        ++far;
      } else if (expected && std::isfinite(d0)) {
        ++shortcut_close;
      } else {
        ++evaluated;
      }
    }
  }
  // Each kind of pair occurs in number.
  EXPECT_GT(shortcut_close, 5000);
  EXPECT_GT(evaluated, 500);
  EXPECT_GT(far, 2000);
}

// InterpolatedCells marks the cells where SurfaceDepthsClose needs no reading:
// every pair of points within 1e-5 pixels in a marked cell is close (at the
// tolerances the depth spans use and at the 2e-6 it may rely on), each marked
// cell interpolates (a point and one 0.4 pixels away agree within its 3%), and
// the marks are the same read four cells at a time or one by one, from any
// first cell. The map has discontinuities, unknown (0) pixels, and infinite,
// NaN and huge depths, which are never marked.
TEST(InterpolatedCells, MarkCellsWhoseClosePointsAgree) {
  std::mt19937 rng(20261225);
  std::uniform_real_distribution<double> unit(0, 1);
  Block depth = RandomDepthMap(rng, 61, 47, 10, 30);
  const std::vector<float> odd = {std::numeric_limits<float>::infinity(),
                                  std::numeric_limits<float>::quiet_NaN(),
                                  std::numeric_limits<float>::max(), -5.0f};
  for (size_t i = 0; i < 40; ++i) {
    depth.depth[static_cast<size_t>(unit(rng) * static_cast<double>(depth.depth.size()))] =
        odd[i % odd.size()];
  }
  int marked = 0, unmarked = 0;
  for (int y = 0; y + 1 < depth.height; ++y) {
    const uint64_t row = InterpolatedCells(depth, y, 0, 59);
    const uint64_t shifted = InterpolatedCells(depth, y, 3, 59);
    for (int x = 0; x + 1 < depth.width; ++x) {
      const bool bit = ((row >> x) & 1) != 0;
      ASSERT_EQ(bit, InterpolatedCells(depth, y, x, x) == 1) << x << " " << y;
      if (x >= 3) {
        ASSERT_EQ(bit, ((shifted >> (x - 3)) & 1) != 0) << x << " " << y;
      }
      if (!bit) {
        ++unmarked;
        continue;
      }
      ++marked;
      for (int p = 0; p < 20; ++p) {
        const double px = x + unit(rng), py = y + unit(rng);
        const double angle = 6.283185307179586 * unit(rng);
        const double r = 1e-5 * unit(rng) / 1.5;
        const double qx = std::clamp(px + r * std::cos(angle), x + 1e-12, x + 1 - 1e-12);
        const double qy = std::clamp(py + r * std::sin(angle), y + 1e-12, y + 1 - 1e-12);
        if (std::floor(qx) != std::floor(px) || std::floor(qy) != std::floor(py)) continue;
        for (double tolerance : {5e-4, 2e-6}) {
          float d0;
          ASSERT_TRUE(SurfaceDepthsClose(depth, px, py, qx, qy, tolerance, &d0))
              << px << " " << py << " -> " << qx << " " << qy;
          ASSERT_TRUE(std::isfinite(d0));
        }
        float d0;
        // (3% of the nearest tap, and the float sums' rounding.)
        const double fx = std::clamp(px + 0.4, x + 0.0, x + 1 - 1e-9);
        EXPECT_TRUE(SurfaceDepthsClose(depth, px, py, fx, py, 0.0301, &d0)) << px << " " << py;
      }
    }
  }
  EXPECT_GT(marked, 1500);
  EXPECT_GT(unmarked, 100);
}

TEST(IntersectDepth, NoSurfaceGivesNoHit) {
  Block empty;
  empty.width = 8;
  empty.height = 6;
  empty.depth.assign(48, 0.0f);
  ViewGeometry g;
  g.fx = g.fy = 10;
  g.cx = 4;
  g.cy = 3;
  g.width = 8;
  g.height = 6;
  glc::Ray ray;
  ray.origin = Eigen::Vector3d::Zero();
  ray.direction = Eigen::Vector3d::UnitZ();
  double t = -1;
  Eigen::Vector2d px;
  EXPECT_FALSE(IntersectDepth(ray, g, empty, 0, std::numeric_limits<double>::infinity(), &t, &px));
}

}  // namespace
}  // namespace rayspace::lightfield

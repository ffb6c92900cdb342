#include "depth/plane_sweep.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "base/error.h"

namespace rayspace::depth {
namespace {

// Integer cost units: a matching cost in [0, 1] times this.
constexpr float kCostScale = 1024;
// Windows whose grey-level variance is below this carry no texture to match
// (8-bit quantisation noise alone is 1.3e-6).
constexpr float kMinVariance = 1e-5f;
constexpr float kTexturelessCost = 0.5f;
// A neighbour that does not see the window: no evidence either way.
constexpr float kUnseenCost = 0.5f;
constexpr int kMaxNeighbours = 32;

struct NeighbourGeometry {
  Eigen::Matrix3d k_rotation_kinv;  // K_n R K_r^-1
  Eigen::Vector3d k_translation;    // K_n t
  Eigen::Matrix3d rotation;         // R (cam_n from cam_r)
  Eigen::Vector3d translation;      // t
  Eigen::Matrix3d k;                // K_n
};

NeighbourGeometry GeometryOf(const calib::Camera& ref, const calib::Camera& neighbour) {
  const Eigen::Isometry3d n_from_r = neighbour.world_from_cam.inverse() * ref.world_from_cam;
  NeighbourGeometry g;
  g.k = PinholeMatrix(neighbour);
  g.rotation = n_from_r.linear();
  g.translation = n_from_r.translation();
  g.k_rotation_kinv = g.k * g.rotation * PinholeMatrix(ref).inverse();
  g.k_translation = g.k * g.translation;
  return g;
}

// The homography reference pixel -> neighbour pixel of the plane at inverse depth d.
Eigen::Matrix3d Homography(const NeighbourGeometry& g, const Eigen::Matrix3d& k_ref_inv, double d) {
  // K_n (R + d t e3^T) K_r^-1 = K_n R K_r^-1 + d (K_n t) (e3^T K_r^-1).
  return g.k_rotation_kinv + d * g.k_translation * k_ref_inv.row(2);
}

// The shift (tx, ty) if `h` is a pure translation (parallel views at the same
// distance from the plane: flights at one altitude, rectified pairs).
std::optional<Eigen::Vector2d> TranslationOf(const Eigen::Matrix3d& h) {
  if (!(std::abs(h(2, 2)) > 0)) return std::nullopt;
  const Eigen::Matrix3d n = h / h(2, 2);
  constexpr double kTolerance = 1e-12;
  if (std::abs(n(0, 0) - 1) > kTolerance || std::abs(n(1, 1) - 1) > kTolerance ||
      std::abs(n(0, 1)) > kTolerance || std::abs(n(1, 0)) > kTolerance ||
      std::abs(n(2, 0)) > kTolerance || std::abs(n(2, 1)) > kTolerance || !(h(2, 2) > 0)) {
    return std::nullopt;
  }
  return Eigen::Vector2d(n(0, 2), n(1, 2));
}

// Warp for a pure shift: one set of bilinear weights for the whole image, so the
// inner loop is four multiply-adds per channel (vectorised).
void WarpShift(const cv::Mat& stats, const Eigen::Vector2d& shift, int margin, cv::Mat& warped,
               cv::Mat& valid) {
  RAYSPACE_CHECK(margin >= 1);
  const int w = stats.cols, hh = stats.rows;
  warped.setTo(cv::Scalar::all(0));
  valid.setTo(0);
  const double ix_d = std::floor(shift.x()), iy_d = std::floor(shift.y());
  if (!(std::abs(ix_d) < 1e6 && std::abs(iy_d) < 1e6)) return;
  const int ix = static_cast<int>(ix_d), iy = static_cast<int>(iy_d);
  const float fx = static_cast<float>(shift.x() - ix_d), fy = static_cast<float>(shift.y() - iy_d);
  // x + shift.x in [margin, w - 1 - margin], likewise y.
  const int x_begin = std::max(0, static_cast<int>(std::ceil(margin - shift.x())));
  const int x_end =
      std::min(warped.cols, static_cast<int>(std::floor(w - 1 - margin - shift.x())) + 1);
  const int y_begin = std::max(0, static_cast<int>(std::ceil(margin - shift.y())));
  const int y_end =
      std::min(warped.rows, static_cast<int>(std::floor(hh - 1 - margin - shift.y())) + 1);
  if (x_begin >= x_end || y_begin >= y_end) return;
  const float w00 = (1 - fx) * (1 - fy), w01 = fx * (1 - fy), w10 = (1 - fx) * fy, w11 = fx * fy;
  // margin >= 1 keeps x + ix + 1 <= w - 1 and y + iy + 1 <= hh - 1.
  for (int y = y_begin; y < y_end; ++y) {
    const float* r0 = stats.ptr<float>(y + iy);
    const float* r1 = stats.ptr<float>(y + iy + 1);
    float* out = warped.ptr<float>(y);
    float* ok = valid.ptr<float>(y);
    const int o = 3 * ix;
    for (int c = 3 * x_begin; c < 3 * x_end; ++c) {
      out[c] = w00 * r0[c + o] + w01 * r0[c + o + 3] + w10 * r1[c + o] + w11 * r1[c + o + 3];
    }
    for (int x = x_begin; x < x_end; ++x) ok[x] = 1;
  }
}

// Warps the neighbour's grey level and window statistics (`stats`: CV_32FC3 of
// grey, window mean, window mean of squares) into the reference through `h`.
// `valid` = 1 where the sample lies in front of the neighbour and at least
// `margin` px inside its image (the whole window is seen), else 0 (and the
// samples 0).
void Warp(const cv::Mat& stats, const Eigen::Matrix3d& h, int margin, cv::Mat& warped,
          cv::Mat& valid) {
  if (const std::optional<Eigen::Vector2d> shift = TranslationOf(h)) {
    WarpShift(stats, *shift, margin, warped, valid);
    return;
  }
  const int w = stats.cols, hh = stats.rows;
  const double lo = margin, max_u = w - 1 - margin, max_v = hh - 1 - margin;
  for (int y = 0; y < warped.rows; ++y) {
    cv::Vec3f* out = warped.ptr<cv::Vec3f>(y);
    float* ok = valid.ptr<float>(y);
    Eigen::Vector3d q = h.col(1) * y + h.col(2);
    const Eigen::Vector3d dq = h.col(0);
    for (int x = 0; x < warped.cols; ++x, q += dq) {
      out[x] = cv::Vec3f(0, 0, 0);
      ok[x] = 0;
      if (!(q.z() > 1e-12)) continue;
      const double inv = 1.0 / q.z();
      const double u = q.x() * inv, v = q.y() * inv;
      if (!(u >= lo && v >= lo && u <= max_u && v <= max_v)) continue;
      const int x0 = std::min(static_cast<int>(u), w - 2);
      const int y0 = std::min(static_cast<int>(v), hh - 2);
      const float fx = static_cast<float>(u - x0), fy = static_cast<float>(v - y0);
      const cv::Vec3f* r0 = stats.ptr<cv::Vec3f>(y0) + x0;
      const cv::Vec3f* r1 = stats.ptr<cv::Vec3f>(y0 + 1) + x0;
      const cv::Vec3f top = r0[0] + fx * (r0[1] - r0[0]);
      const cv::Vec3f bottom = r1[0] + fx * (r1[1] - r1[0]);
      out[x] = top + fy * (bottom - top);
      ok[x] = 1;
    }
  }
}

struct Buffers {
  cv::Mat warped, valid, grey, product, mean_ij;
  std::vector<cv::Mat> costs;  // per neighbour, CV_32FC1, < 0 = no cost
};

}  // namespace

SweepResult PlaneSweep(const StereoView& ref, const std::vector<const StereoView*>& neighbours,
                       const DepthRange& range, const SweepOptions& options) {
  RAYSPACE_CHECK(options.window >= 3 && options.window % 2 == 1, "window " << options.window);
  RAYSPACE_CHECK(options.hypotheses >= 3, "hypotheses " << options.hypotheses);
  RAYSPACE_CHECK(!neighbours.empty() && neighbours.size() <= kMaxNeighbours);
  RAYSPACE_CHECK(range.near > 0 && range.far > range.near, range.near << " " << range.far);
  const int width = ref.grey.cols, height = ref.grey.rows, count = options.hypotheses;
  const int n = static_cast<int>(neighbours.size());
  const int best_of = options.best_of > 0 ? std::min(options.best_of, n) : (n + 1) / 2;
  const cv::Size window(options.window, options.window);
  const double d_min = range.InverseMin(), d_max = range.InverseMax();
  const double d_step = (d_max - d_min) / (count - 1);
  const Eigen::Matrix3d k_ref_inv = PinholeMatrix(ref.camera).inverse();
  std::vector<NeighbourGeometry> geometry;
  for (const StereoView* neighbour : neighbours) {
    geometry.push_back(GeometryOf(ref.camera, neighbour->camera));
  }

  // Window statistics: the reference's, and each neighbour's (grey, mean,
  // mean of squares), warped with the grey levels. Box filtering and warping
  // commute for the translations of a sweep between parallel views, and nearly
  // so for the small rotations between neighbours; only the cross term is
  // filtered per plane.
  const auto window_stats = [&](const cv::Mat& grey, cv::Mat& mean, cv::Mat& variance) {
    cv::Mat mean_sq;
    cv::boxFilter(grey, mean, CV_32F, window);
    cv::boxFilter(grey.mul(grey), mean_sq, CV_32F, window);
    variance = mean_sq - mean.mul(mean);
  };
  cv::Mat mean_i, var_i;
  window_stats(ref.grey, mean_i, var_i);
  std::vector<cv::Mat> neighbour_stats(n);
  for (int j = 0; j < n; ++j) {
    cv::Mat mean, variance;
    window_stats(neighbours[j]->grey, mean, variance);
    cv::merge(std::vector<cv::Mat>{neighbours[j]->grey, mean, variance}, neighbour_stats[j]);
  }
  const int margin = options.window / 2;

  // --- Matching cost per hypothesis (slice-major), in parallel. -------------
  std::vector<cv::Mat> slices(count);
  tbb::enumerable_thread_specific<Buffers> buffers;
  tbb::parallel_for(0, count, [&](int k) {
    Buffers& b = buffers.local();
    if (b.warped.empty()) {
      b.warped.create(height, width, CV_32FC3);
      for (cv::Mat* m : {&b.valid, &b.grey, &b.product}) m->create(height, width, CV_32FC1);
      b.costs.assign(n, cv::Mat());
      for (cv::Mat& c : b.costs) c.create(height, width, CV_32FC1);
    }
    const double d = d_min + d_step * k;
    for (int j = 0; j < n; ++j) {
      Warp(neighbour_stats[j], Homography(geometry[j], k_ref_inv, d), margin, b.warped, b.valid);
      cv::extractChannel(b.warped, b.grey, 0);
      cv::multiply(b.grey, ref.grey, b.product);
      cv::boxFilter(b.product, b.mean_ij, CV_32F, window);
      for (int y = 0; y < height; ++y) {
        const float* ok = b.valid.ptr<float>(y);
        const cv::Vec3f* wj = b.warped.ptr<cv::Vec3f>(y);
        const float* mij = b.mean_ij.ptr<float>(y);
        const float* mi = mean_i.ptr<float>(y);
        const float* vi = var_i.ptr<float>(y);
        float* c = b.costs[j].ptr<float>(y);
        for (int x = 0; x < width; ++x) {
          if (ok[x] == 0) {  // the window is not seen
            c[x] = -1;
            continue;
          }
          const float mj = wj[x][1], var_j = wj[x][2];
          if (vi[x] < kMinVariance || var_j < kMinVariance) {
            c[x] = kTexturelessCost;
            continue;
          }
          const float ncc = (mij[x] - mi[x] * mj) / std::sqrt(vi[x] * var_j);
          c[x] = std::clamp(0.5f * (1 - ncc), 0.0f, 1.0f);
        }
      }
    }
    cv::Mat slice(height, width, CV_16UC1);
    std::array<float, kMaxNeighbours> seen;
    std::array<const float*, kMaxNeighbours> rows;
    for (int y = 0; y < height; ++y) {
      uint16_t* s = slice.ptr<uint16_t>(y);
      for (int j = 0; j < n; ++j) rows[j] = b.costs[j].ptr<float>(y);
      for (int x = 0; x < width; ++x) {
        int m = 0;
        for (int j = 0; j < n; ++j) {
          const float c = rows[j][x];
          if (c >= 0) seen[m++] = c;
        }
        // Neighbours missing from the best `best_of` count as unseen.
        const int use = std::min(best_of, m);
        for (int i = 1; i < m; ++i) {  // insertion sort: m is a few neighbours
          const float v = seen[i];
          int j = i;
          for (; j > 0 && seen[j - 1] > v; --j) seen[j] = seen[j - 1];
          seen[j] = v;
        }
        float sum = static_cast<float>(best_of - use) * kUnseenCost;
        for (int i = 0; i < use; ++i) sum += seen[i];
        const float cost = sum / static_cast<float>(best_of);
        s[x] = static_cast<uint16_t>(cost * kCostScale + 0.5f);
      }
    }
    slices[k] = slice;
  });

  // --- Pixel-major volume, aggregation. -------------------------------------
  std::vector<uint16_t> volume(static_cast<size_t>(width) * height * count);
  tbb::parallel_for(0, height, [&](int y) {
    for (int k = 0; k < count; ++k) {
      const uint16_t* s = slices[k].ptr<uint16_t>(y);
      uint16_t* v = volume.data() + static_cast<size_t>(y) * width * count + k;
      for (int x = 0; x < width; ++x) v[static_cast<size_t>(x) * count] = s[x];
    }
  });
  slices.clear();
  const std::vector<uint16_t> total =
      AggregateSemiGlobal(volume, width, height, count, ref.grey, options.semi_global);

  // --- Winner, sub-hypothesis refinement, visibility. ------------------------
  SweepResult result;
  result.depth = cv::Mat(height, width, CV_32FC1, cv::Scalar(0));
  result.cost = cv::Mat(height, width, CV_32FC1, cv::Scalar(1));
  tbb::parallel_for(0, height, [&](int y) {
    float* depth = result.depth.ptr<float>(y);
    float* cost = result.cost.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      const size_t p = (static_cast<size_t>(y) * width + x) * count;
      const uint16_t* s = total.data() + p;
      const int best = static_cast<int>(std::min_element(s, s + count) - s);
      if (best == 0 || best == count - 1) continue;
      const double a = s[best - 1], b = s[best], c = s[best + 1];
      const double curvature = a - 2 * b + c;
      const double offset = curvature > 0 ? std::clamp(0.5 * (a - c) / curvature, -0.5, 0.5) : 0;
      const double d = d_min + d_step * (best + offset);
      if (!(d > 0)) continue;
      // Seen by at least one neighbour at this depth (window inside its image)?
      const Eigen::Vector3d ray = k_ref_inv * Eigen::Vector3d(x, y, 1);
      bool seen = false;
      for (int j = 0; j < n && !seen; ++j) {
        const Eigen::Vector3d point = geometry[j].rotation * (ray / d) + geometry[j].translation;
        if (!(point.z() > 0)) continue;
        const Eigen::Vector3d q = geometry[j].k * point;
        const double u = q.x() / q.z(), v = q.y() / q.z();
        seen = u >= margin && v >= margin && u <= neighbours[j]->grey.cols - 1 - margin &&
               v <= neighbours[j]->grey.rows - 1 - margin;
      }
      if (!seen) continue;
      depth[x] = static_cast<float>(1.0 / d);
      cost[x] = volume[p + best] / kCostScale;
    }
  });
  return result;
}

}  // namespace rayspace::depth

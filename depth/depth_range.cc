#include "depth/depth_range.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "base/error.h"

namespace rayspace::depth {
namespace {

std::string Text(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// z of a world point in `camera`'s frame.
double DepthIn(const calib::Camera& camera, const Eigen::Vector3d& point_in_world) {
  return (camera.world_from_cam.inverse() * point_in_world).z();
}

}  // namespace

DepthRange CheckUserDepthRange(double near, double far) {
  if (!std::isfinite(near) || !std::isfinite(far)) {
    throw InputError("--depth-range: expected two finite numbers NEAR FAR, got " + Text(near) +
                     " " + Text(far));
  }
  if (!(near > 0) || !(far > near)) {
    throw InputError("--depth-range: expected 0 < NEAR < FAR (metres), got " + Text(near) + " " +
                     Text(far));
  }
  return {near, far};
}

std::optional<DepthRange> SharedFrustum(const calib::Camera& ref, const calib::Camera& other) {
  const double baseline = (calib::CameraCenter(ref) - calib::CameraCenter(other)).norm();
  // Centres closer than this (relative to the larger distance from the origin,
  // i.e. rounding of stored poses) do not give parallax.
  const double scale =
      std::max({1.0, calib::CameraCenter(ref).norm(), calib::CameraCenter(other).norm()});
  if (!(baseline > 1e-9 * scale)) return std::nullopt;
  constexpr int kGrid = 9, kDepths = 96;
  std::vector<Eigen::Vector3d> directions;  // camera frame, z = 1
  for (int j = 0; j < kGrid; ++j) {
    for (int i = 0; i < kGrid; ++i) {
      const Eigen::Vector2d pixel((ref.width - 1) * (i + 0.5) / kGrid,
                                  (ref.height - 1) * (j + 0.5) / kGrid);
      const std::optional<Eigen::Vector2d> xy = calib::PixelToNormalized(ref.intrinsics, pixel);
      if (xy) directions.emplace_back(xy->x(), xy->y(), 1.0);
    }
  }
  if (directions.empty()) return std::nullopt;
  std::optional<double> near, far;
  bool seen_at_last = false;
  for (int k = 0; k < kDepths; ++k) {
    const double z = baseline * std::pow(10.0, -3.0 + 8.0 * k / (kDepths - 1));
    int seen = 0;
    for (const Eigen::Vector3d& d : directions) {
      if (calib::WorldToPixel(other, ref.world_from_cam * (z * d))) ++seen;
    }
    const bool shared = seen >= kMinFrustumOverlap * static_cast<double>(directions.size());
    if (shared) {
      if (!near) near = z;
      far = z;
    }
    seen_at_last = shared && k == kDepths - 1;
  }
  if (!near) return std::nullopt;
  DepthRange range;
  range.near = *near;
  range.far = seen_at_last ? std::numeric_limits<double>::infinity() : *far;
  if (!(range.far > range.near)) range.far = range.near * 10;  // one sample: a decade around it
  return range;
}

std::optional<DepthRange> RangeFromPoints(const calib::Camera& camera,
                                          const std::vector<Eigen::Vector3d>& points_in_world,
                                          const DepthRange& limit, double low_quantile,
                                          double margin, size_t min_points, double dense_gap) {
  std::vector<double> inverse;
  inverse.reserve(points_in_world.size());
  for (const Eigen::Vector3d& point : points_in_world) {
    if (!calib::WorldToPixel(camera, point)) continue;
    const double z = DepthIn(camera, point);
    if (z > 0) inverse.push_back(1.0 / z);
  }
  if (inverse.size() < std::max<size_t>(min_points, 1)) return std::nullopt;
  std::sort(inverse.begin(), inverse.end());
  const auto quantile_index = [&](double q) {
    const size_t i = static_cast<size_t>(std::lround(q * static_cast<double>(inverse.size() - 1)));
    return std::min(i, inverse.size() - 1);
  };
  size_t i_lo = quantile_index(low_quantile), i_hi = quantile_index(1 - low_quantile);
  const double gap = dense_gap * (inverse[i_hi] - inverse[i_lo]);
  while (i_hi + 1 < inverse.size() && inverse[i_hi + 1] - inverse[i_hi] <= gap) ++i_hi;
  while (i_lo > 0 && inverse[i_lo] - inverse[i_lo - 1] <= gap) --i_lo;
  const double lo = inverse[i_lo], hi = inverse[i_hi];
  // A scene at one depth (a wall) still gets a range: 5 % of its inverse depth.
  const double span = std::max(hi - lo, 0.05 * hi);
  const double inverse_min = std::max(lo - margin * span, limit.InverseMin());
  const double inverse_max = std::min(hi + margin * span, limit.InverseMax());
  if (!(inverse_max > inverse_min) || !(inverse_max > 0)) return std::nullopt;
  DepthRange range;
  range.near = 1.0 / inverse_max;
  range.far = inverse_min > 0 ? 1.0 / inverse_min : std::numeric_limits<double>::infinity();
  return range;
}

}  // namespace rayspace::depth

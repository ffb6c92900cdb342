#include "mosaic/mosaic_frame.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "base/error.h"

namespace rayspace::mosaic {

glc::TwoPlaneFrame ChooseFrame(const Layout& layout, const std::vector<Fragment>& fragments) {
  std::vector<std::vector<glc::Ray>> rays(fragments.size());
  size_t count = 0;
  for (size_t i = 0; i < fragments.size(); ++i) {
    rays[i] = RepresentativeRays(fragments[i]);
    count += rays[i].size();
  }
  if (count == 0) throw InputError(layout.where + ": fragments: no usable rays");

  glc::TwoPlaneFrame frame;
  if (layout.frame) {
    frame = glc::MakeTwoPlaneFrame(layout.frame->normal, layout.frame->origin,
                                   layout.frame->spacing);
  } else {
    Eigen::Vector3d direction_sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d origin_sum = Eigen::Vector3d::Zero();
    for (const auto& list : rays) {
      for (const auto& ray : list) {
        direction_sum += ray.direction.normalized();
        origin_sum += ray.origin;
      }
    }
    // The rays must agree on a hemisphere; a mean direction much shorter than the
    // count means they point every which way (e.g. a full turntable).
    if (direction_sum.norm() < 0.1 * static_cast<double>(count)) {
      throw InputError(layout.where +
                       ": the fragments' rays point in too many directions for one two-plane "
                       "frame; give an explicit \"frame\" or use fewer fragments");
    }
    const Eigen::Vector3d normal = direction_sum.normalized();
    const Eigen::Vector3d origin = origin_sum / static_cast<double>(count);
    double spread2 = 0;
    for (const auto& list : rays) {
      for (const auto& ray : list) spread2 += (ray.origin - origin).squaredNorm();
    }
    const double spread = std::sqrt(spread2 / static_cast<double>(count));
    double spacing = 1.0;
    const double to_plane =
        std::abs(normal.z()) > 1e-3 ? (layout.radiance.plane_z - origin.z()) / normal.z() : -1.0;
    if (to_plane > 1e-9 * std::max(1.0, origin.norm())) {
      spacing = to_plane;
    } else if (spread > 1e-9 * std::max(1.0, origin.norm())) {
      spacing = spread;
    }
    frame = glc::MakeTwoPlaneFrame(normal, origin, spacing);
  }

  const Eigen::Vector3d normal = frame.world_from_frame.linear().col(2);
  const double min_cos = std::cos(kMaxRayAngleDeg * std::numbers::pi / 180.0);
  for (size_t i = 0; i < fragments.size(); ++i) {
    for (const auto& ray : rays[i]) {
      const double cosine = ray.direction.normalized().dot(normal);
      if (cosine < min_cos) {
        std::ostringstream message;
        message << layout.where << ": fragments[" << i << "]: a ray of this fragment makes "
                << std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / std::numbers::pi
                << " degrees with the mosaic frame's normal (" << normal.transpose()
                << "; at most " << kMaxRayAngleDeg
                << " allowed): its rays cannot share one two-plane frame with the others";
        throw InputError(message.str());
      }
    }
  }
  return frame;
}

}  // namespace rayspace::mosaic

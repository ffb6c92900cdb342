#include "lightfield/footprints.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include <Eigen/Geometry>

#include "calib/camera.h"

namespace rayspace::lightfield {

FootprintGrid::FootprintGrid(const calib::Sequence& sequence, const glc::Plane& plane)
    : plane_(plane) {
  glc::PlaneBasis(plane_.normal, &plane_e1_, &plane_e2_);
  for (size_t i = 0; i < sequence.views.size(); ++i) all_views_.push_back(static_cast<int>(i));
  Build(sequence);
}

void FootprintGrid::Build(const calib::Sequence& sequence) {
  // Footprint of each view on the plane from rays through its border (8 per
  // edge, so distortion is followed), widened by 10% (scene points above the
  // plane are seen near the footprint's edge).
  std::vector<Eigen::AlignedBox2d> boxes(sequence.views.size());
  Eigen::AlignedBox2d all;
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    const calib::Camera& camera = sequence.views[i].camera;
    bool bounded = true;
    Eigen::AlignedBox2d box;
    constexpr int kPerEdge = 8;
    for (int e = 0; e < 4 * kPerEdge && bounded; ++e) {
      const double s = static_cast<double>(e % kPerEdge) / kPerEdge;
      const double w = camera.width - 0.5, h = camera.height - 0.5;
      Eigen::Vector2d px;
      switch (e / kPerEdge) {
        case 0:
          px = {-0.5 + s * (w + 0.5), -0.5};
          break;
        case 1:
          px = {w, -0.5 + s * (h + 0.5)};
          break;
        case 2:
          px = {w - s * (w + 0.5), h};
          break;
        default:
          px = {-0.5, h - s * (h + 0.5)};
          break;
      }
      const auto ray = calib::TryPixelToRay(camera, px);
      if (!ray || std::abs(ray->direction.dot(plane_.normal)) < 1e-9) {
        bounded = false;
        break;
      }
      const double t = glc::PlaneRayParameter(plane_, ray->origin, ray->direction);
      // Rays nearly along the plane reach absurdly far: treat as unbounded.
      const double height = std::abs(glc::SignedDistance(plane_, ray->origin));
      if (!(t > 0) || t * ray->direction.norm() > 20 * std::max(height, 1e-9)) {
        bounded = false;
        break;
      }
      box.extend(PlaneXy(ray->origin + t * ray->direction));
    }
    if (!bounded) {
      unbounded_.push_back(static_cast<int>(i));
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
  grid_cell_ = std::max(size.x(), size.y()) / kGridCells;
  grid_min_ = all.min();
  grid_nx_ = std::max(1, static_cast<int>(std::ceil(size.x() / grid_cell_)));
  grid_ny_ = std::max(1, static_cast<int>(std::ceil(size.y() / grid_cell_)));
  grid_.assign(static_cast<size_t>(grid_nx_) * grid_ny_, {});
  for (size_t i = 0; i < boxes.size(); ++i) {
    if (boxes[i].isEmpty()) continue;
    const int x0 = std::clamp(static_cast<int>((boxes[i].min().x() - grid_min_.x()) / grid_cell_),
                              0, grid_nx_ - 1);
    const int x1 = std::clamp(static_cast<int>((boxes[i].max().x() - grid_min_.x()) / grid_cell_),
                              0, grid_nx_ - 1);
    const int y0 = std::clamp(static_cast<int>((boxes[i].min().y() - grid_min_.y()) / grid_cell_),
                              0, grid_ny_ - 1);
    const int y1 = std::clamp(static_cast<int>((boxes[i].max().y() - grid_min_.y()) / grid_cell_),
                              0, grid_ny_ - 1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x)
        grid_[static_cast<size_t>(y) * grid_nx_ + x].push_back(static_cast<int>(i));
    }
  }
  for (std::vector<int>& cell : grid_) {
    cell.insert(cell.end(), unbounded_.begin(), unbounded_.end());
    std::sort(cell.begin(), cell.end());
  }
}

std::span<const int> FootprintGrid::Candidates(const glc::Ray& ray, int* list) const {
  const double t = glc::PlaneRayParameter(plane_, ray.origin, ray.direction);
  const int id = CandidateId(t, ray.origin + t * ray.direction);
  if (list != nullptr) *list = id;
  return CandidateList(id);
}

int FootprintGrid::CandidateId(double t, const Eigen::Vector3d& point) const {
  if (!(t > 0) || grid_.empty()) return kAllViews;
  const Eigen::Vector2d p = PlaneXy(point);
  const double gx = (p.x() - grid_min_.x()) / grid_cell_, gy = (p.y() - grid_min_.y()) / grid_cell_;
  if (gx >= 0 && gy >= 0 && gx < grid_nx_ && gy < grid_ny_) {
    return static_cast<int>(static_cast<size_t>(gy) * grid_nx_ + static_cast<size_t>(gx));
  }
  return kOutsideGrid;
}

}  // namespace rayspace::lightfield

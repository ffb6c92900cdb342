// Internal to lightfield/ (not installed, not for other modules): candidate views of
// a ray, cheaply, from the views' footprints on the proxy plane (light_field.h, step 1).
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "calib/sequence.h"
#include "glc/plane.h"
#include "glc/ray.h"

namespace rayspace::lightfield {

// The views' footprints on a plane in a bucket grid, in plane coordinates (along
// the plane's basis e1, e2 from its point). A ray's candidates are the views whose
// footprint covers the cell of its point on the plane, plus the views whose
// footprint is unbounded (oblique views seeing the horizon), which are candidates
// everywhere; a ray that misses the plane (or a sequence without any bounded
// footprint) has every view as candidate.
class FootprintGrid {
 public:
  FootprintGrid() = default;
  // The footprints of the (validated) cameras of `sequence` on `plane` (unit normal).
  FootprintGrid(const calib::Sequence& sequence, const glc::Plane& plane);

  // The candidate views of a ray (ascending) and their list's id: a grid cell,
  // kOutsideGrid (unbounded views only) or kAllViews.
  static constexpr int kOutsideGrid = -1, kAllViews = -2;
  std::span<const int> Candidates(const glc::Ray& ray, int* list = nullptr) const;
  // The list id of a ray with plane parameter t and plane point origin + t direction.
  int CandidateId(double t, const Eigen::Vector3d& point) const;
  std::span<const int> CandidateList(int list) const {
    return list == kAllViews      ? std::span<const int>(all_views_)
           : list == kOutsideGrid ? std::span<const int>(unbounded_)
                                  : std::span<const int>(grid_[list]);
  }

 private:
  void Build(const calib::Sequence& sequence);
  Eigen::Vector2d PlaneXy(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - plane_.point;
    return {d.dot(plane_e1_), d.dot(plane_e2_)};
  }

  glc::Plane plane_;
  Eigen::Vector3d plane_e1_ = Eigen::Vector3d::UnitX(), plane_e2_ = Eigen::Vector3d::UnitY();
  Eigen::Vector2d grid_min_ = Eigen::Vector2d::Zero();
  double grid_cell_ = 1;
  int grid_nx_ = 0, grid_ny_ = 0;
  std::vector<std::vector<int>> grid_;  // grid_ny_ * grid_nx_ cells: their views and the
                                        // unbounded ones, ascending
  std::vector<int> unbounded_;          // views whose footprint is unbounded
  std::vector<int> all_views_;
};

}  // namespace rayspace::lightfield

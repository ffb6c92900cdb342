// Ray blending of overlapping fragments (paper sec. 4.3, Algorithm 1).
//
// For a point P covered by fragments F (|F| >= 2), d_f is the shortest distance
// from P to the part of fragment f that no other fragment overlaps (its
// "exclusive part" E_f = f minus the union of the others, closed). The weights are
// w_f = (1 / d_f) / sum_g (1 / d_g): a fragment whose exclusive part touches P
// (d_f = 0) gets weight 1 (the others 0); two fragments give w_A = d_B / (d_A + d_B),
// 1/2 half-way between their exclusive parts; a fragment without an exclusive
// part (entirely overlapped) gets 0; if no fragment in F has one, the weights are
// equal. The blended ray is sum_f w_f r_f in (s,t,u,v) (an affine combination,
// so affine relations are preserved, as sec. 4.2 requires).
//
// Distances are exact: the boundary of E_f is made of pieces of the polygons'
// edges (split where edges cross), a piece belonging to it if its midpoint is on
// f's boundary and strictly inside no other polygon, or on another polygon's
// boundary, strictly inside f and strictly inside no third polygon.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

namespace rayspace::mosaic {

class OverlapGeometry {
 public:
  using Polygon = std::vector<Eigen::Vector2d>;
  // Polygons in output pixels (each >= 3 points, not self-crossing).
  explicit OverlapGeometry(std::vector<Polygon> polygons);

  size_t size() const { return polygons_.size(); }
  const Polygon& polygon(size_t f) const { return polygons_[f]; }
  // Whether fragment f has a non-empty exclusive part.
  bool HasExclusivePart(size_t f) const { return !exclusive_[f].empty(); }
  // Distance from p to the closure of E_f; +inf if E_f is empty. For p inside E_f
  // (covered by f alone) this is the distance to E_f's boundary, not 0: callers
  // use it only for points covered by several fragments.
  double DistanceToExclusive(size_t f, const Eigen::Vector2d& p) const;

 private:
  struct Segment {
    Eigen::Vector2d a, b;
  };
  std::vector<Polygon> polygons_;
  std::vector<std::vector<Segment>> exclusive_;  // boundary pieces of E_f
};

// Normalised weights from distances (see the file comment); distances <= 1e-9 px
// count as 0. Infinite distances give weight 0 unless all are infinite.
std::vector<double> BlendWeights(std::span<const double> distances);

}  // namespace rayspace::mosaic

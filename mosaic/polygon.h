// Polygon predicates in pixel coordinates: crops of fragments (sec. 4.2), their
// overlaps (Algorithm 1) and their coverage of mesh cells.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rayspace::mosaic {

// z of the 3D cross product of (a, 0) and (b, 0).
double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b);
// Distance from p to the segment [a, b] (a point if a == b).
double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b);

// Signed area (positive for positive orientation in x right / y down numbers).
double PolygonArea(const std::vector<Eigen::Vector2d>& polygon);
// True if two non-adjacent edges intersect (touching included).
bool PolygonSelfIntersects(const std::vector<Eigen::Vector2d>& polygon);
// Closed point-in-polygon (points within 1e-9 px of the boundary count as inside).
bool PointInPolygon(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& point);
// Strictly inside (points within 1e-9 px of the boundary count as outside).
bool PointStrictlyInPolygon(const std::vector<Eigen::Vector2d>& polygon,
                            const Eigen::Vector2d& point);
// The polygon mapped by an affine transform.
std::vector<Eigen::Vector2d> TransformPolygon(const Eigen::Affine2d& transform,
                                              const std::vector<Eigen::Vector2d>& polygon);
// Whether the polygon intersects the closed rectangle [x0, x1] x [y0, y1].
bool PolygonIntersectsRect(const std::vector<Eigen::Vector2d>& polygon, double x0, double y0,
                           double x1, double y1);

}  // namespace rayspace::mosaic

// Each view's best neighbours for matching, by baseline and shared field of view,
// for any poses (flights, turntables, unordered sets); never by index.
//
// Two stages, because how much two views share depends on the scene's depth:
//  - CandidateNeighbours, before any depth is known: the views with a shared
//    frustum (depth_range.h SharedFrustum), nearest camera centres first.
//  - SelectNeighbours, once sample points of the reference view's scene are
//    known (a coarse sweep, or sparse points): every other view scored by
//      score = overlap * w(angle)
//    overlap = share of the points it sees (in front, inside its image), angle =
//    median triangulation angle at those points, and
//      w = angle / 3 deg below 3 deg (depth precision falls with the angle),
//          1 from 3 to 30 deg,
//          falling linearly to 0 at 60 deg (appearance changes, occlusions grow).
//    Views with overlap < kMinOverlap or angle < 0.5 deg are never chosen. Ties go
//    to the shorter baseline.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "calib/camera.h"

namespace rayspace::depth {

inline constexpr double kMinOverlap = 0.1;

struct Neighbour {
  int view = -1;
  double overlap = 0;    // share of the reference's sample points it sees
  double angle_deg = 0;  // median triangulation angle
  double score = 0;
};

// Up to `count` views (indices into `cameras`) sharing a frustum with cameras[ref].
std::vector<int> CandidateNeighbours(const std::vector<calib::Camera>& cameras, int ref, int count);

// Up to `count` best views for cameras[ref] given points of its scene (see the file
// comment), best first. Empty if no view qualifies.
std::vector<Neighbour> SelectNeighbours(const std::vector<calib::Camera>& cameras, int ref,
                                        const std::vector<Eigen::Vector3d>& points_in_world,
                                        int count);

}  // namespace rayspace::depth

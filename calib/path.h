// Virtual camera paths with exact poses: flights over a scene and turntables
// around an object. Synthetic tests render these views, so they are ground truth.
//
// Angles are in degrees in the options (they come from the command line) and
// named *_deg. World frame z up. Headings are azimuths in the xy plane measured
// from +x towards +y (counter-clockwise seen from above): 0 = +x, 90 = +y.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "calib/camera.h"
#include "calib/sequence.h"

namespace rayspace::calib {

// Image size and focal length shared by the generators: focal_px if > 0, else
// from horizontal_fov_deg; principal point at the image centre
// ((width-1)/2, (height-1)/2); square pixels, no skew, no distortion.
struct ImageOptions {
  int width = 640;
  int height = 480;
  double focal_px = 0;  // > 0 overrides the field of view
  double horizontal_fov_deg = 60;
};
Intrinsics MakeIntrinsics(const ImageOptions& options);  // throws InputError

enum class FlightShape {
  kLine,       // straight from `from` to `to` at `altitude`
  kArc,        // circle arc around arc_center, radius arc_radius, from arc_start_deg to arc_end_deg
  kWaypoints,  // centripetal Catmull-Rom curve through `waypoints` (x, y, z)
};

// A flight: camera centres on the curve, equally spaced along its arc length.
// The camera looks along the horizontal direction of travel turned by
// heading_offset_deg (+90 = to the left, -90 = to the right), tilted down by
// pitch_deg below the horizon (90 = nadir, straight down; 0 = horizontal).
// For a nadir view, image "up" (-y) points along the turned heading.
struct FlightPathOptions {
  FlightShape shape = FlightShape::kLine;
  // kLine (defaults: across a 200 m x 200 m scene centred at the origin).
  Eigen::Vector2d from{-100, 0};
  Eigen::Vector2d to{100, 0};
  double altitude = 80;  // metres, z of the line and the arc
  // Alternatively (line_length > 0): the line starts at `from` and runs
  // line_length metres along the heading line_heading_deg; `to` is ignored.
  double line_length = 0;
  double line_heading_deg = 0;
  // kArc.
  Eigen::Vector2d arc_center{0, 0};
  double arc_radius = 100;
  double arc_start_deg = -60;
  double arc_end_deg = 60;  // end < start flies clockwise
  // kWaypoints: at least 2 distinct points (x, y, z); the curve passes through all.
  std::vector<Eigen::Vector3d> waypoints;
  // Sampling: frame_count > 0 places that many frames from start to end (1 =
  // the start only); otherwise spacing (metres along the path) > 0 places frames
  // at 0, spacing, 2 spacing, ... <= length.
  int frame_count = 60;
  double spacing = 0;
  // Look.
  double pitch_deg = 90;
  double heading_offset_deg = 0;
  ImageOptions image;
};
// Throws InputError for impossible options (naming the option).
std::vector<Camera> GenerateFlightPath(const FlightPathOptions& options);

// The flight curve's points at arc lengths s in [0, FlightPathLength] (clamped).
std::vector<Eigen::Vector3d> FlightPathPoints(const FlightPathOptions& options,
                                              const std::vector<double>& s);
double FlightPathLength(const FlightPathOptions& options);

// A turntable: cameras on a circle of `radius` around `axis` through `center`,
// raised by elevation_deg above the plane normal to the axis, optical axes
// through `center`, image "up" towards +axis. Angles run right-handed about the
// axis from a reference direction (the world axis least aligned with `axis`,
// made perpendicular; +x for the default z axis), from start_deg to end_deg.
// A full turn (|end - start| = 360) does not repeat the start view: frames are at
// start + i * 360 / frame_count; otherwise start and end are both included.
struct TurntableOptions {
  Eigen::Vector3d center{0, 0, 0};
  Eigen::Vector3d axis{0, 0, 1};
  double radius = 5;
  double elevation_deg = 20;  // |elevation| < 90
  double start_deg = 0;
  double end_deg = 360;
  int frame_count = 36;
  ImageOptions image;
};
std::vector<Camera> GenerateTurntable(const TurntableOptions& options);

// The generated cameras as a sequence (kind flight_path / turntable with its
// centre and axis) whose views are named as ViewsForCameras does below
// `base_dir`; the options are recorded in metadata["generator"].
Sequence MakeFlightPathSequence(const FlightPathOptions& options,
                                const std::filesystem::path& base_dir, bool with_depth);
Sequence MakeTurntableSequence(const TurntableOptions& options,
                               const std::filesystem::path& base_dir, bool with_depth);

}  // namespace rayspace::calib

#include "calib/path.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include <ceres/jet.h>

#include "base/error.h"
#include "base/limits.h"

namespace rayspace::calib {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
// Samples per Catmull-Rom segment for the arc-length table. The table only
// decides where along the curve the frames go (spacing accurate to ~1e-7 of a
// segment); the centres themselves are evaluated on the curve exactly.
constexpr int kArcLengthSamples = 2048;

struct CurvePoint {
  Eigen::Vector3d point;
  Eigen::Vector3d tangent;  // d point / d s, need not be unit
};

// Centripetal Catmull-Rom (alpha = 1/2) through P0..Pn-1, evaluated with the
// Barry-Goldman pyramid on segment [P1, P2] of four control points; templated
// so that the tangent comes from dual numbers.
template <typename T>
Eigen::Matrix<T, 3, 1> CatmullRom(const std::array<Eigen::Vector3d, 4>& p,
                                  const std::array<double, 4>& knot, const T& t) {
  using V = Eigen::Matrix<T, 3, 1>;
  const auto lerp = [&](const V& a, const V& b, double ta, double tb) -> V {
    return a * ((T(tb) - t) / (tb - ta)) + b * ((t - T(ta)) / (tb - ta));
  };
  const V p0 = p[0].cast<T>(), p1 = p[1].cast<T>(), p2 = p[2].cast<T>(), p3 = p[3].cast<T>();
  const V a1 = lerp(p0, p1, knot[0], knot[1]);
  const V a2 = lerp(p1, p2, knot[1], knot[2]);
  const V a3 = lerp(p2, p3, knot[2], knot[3]);
  const V b1 = lerp(a1, a2, knot[0], knot[2]);
  const V b2 = lerp(a2, a3, knot[1], knot[3]);
  return lerp(b1, b2, knot[1], knot[2]);
}

class WaypointCurve {
 public:
  explicit WaypointCurve(const std::vector<Eigen::Vector3d>& waypoints) {
    if (waypoints.size() < 2) throw InputError("waypoints: need at least 2 points");
    points_ = waypoints;
    for (size_t i = 0; i < points_.size(); ++i) {
      if (!points_[i].allFinite())
        throw InputError("waypoints[" + std::to_string(i) + "]: not finite");
      if (i > 0 && (points_[i] - points_[i - 1]).norm() < 1e-9) {
        throw InputError("waypoints[" + std::to_string(i) + "]: equals the previous waypoint");
      }
    }
    // Phantom end points continue the first and last segments straight.
    const size_t n = points_.size();
    controls_.push_back(2 * points_[0] - points_[1]);
    controls_.insert(controls_.end(), points_.begin(), points_.end());
    controls_.push_back(2 * points_[n - 1] - points_[n - 2]);
    knots_.push_back(0);
    for (size_t i = 1; i < controls_.size(); ++i) {
      knots_.push_back(knots_.back() + std::sqrt((controls_[i] - controls_[i - 1]).norm()));
    }
    // Arc-length table: cumulative chord length at kArcLengthSamples per segment.
    table_s_.push_back(0);
    for (size_t segment = 0; segment + 1 < n; ++segment) {
      Eigen::Vector3d previous = Evaluate(segment, 0.0).point;
      for (int k = 1; k <= kArcLengthSamples; ++k) {
        const Eigen::Vector3d current = Evaluate(segment, double(k) / kArcLengthSamples).point;
        table_s_.push_back(table_s_.back() + (current - previous).norm());
        previous = current;
      }
    }
  }

  double length() const { return table_s_.back(); }

  CurvePoint At(double s) const {
    s = std::clamp(s, 0.0, length());
    const auto it = std::upper_bound(table_s_.begin(), table_s_.end(), s);
    size_t index =
        std::min<size_t>(std::max<ptrdiff_t>(it - table_s_.begin(), 1), table_s_.size() - 1) - 1;
    const double ds = table_s_[index + 1] - table_s_[index];
    const double fraction = ds > 0 ? (s - table_s_[index]) / ds : 0;
    const double global = (index + fraction) / kArcLengthSamples;  // segment + local parameter
    const size_t segment = std::min<size_t>(static_cast<size_t>(global), points_.size() - 2);
    return Evaluate(segment, global - segment);
  }

 private:
  // Point and tangent on `segment` (between waypoints segment and segment+1) at
  // local parameter u in [0, 1].
  CurvePoint Evaluate(size_t segment, double u) const {
    std::array<Eigen::Vector3d, 4> p;
    std::array<double, 4> knot;
    for (int i = 0; i < 4; ++i) {
      p[i] = controls_[segment + i];
      knot[i] = knots_[segment + i];
    }
    using Jet = ceres::Jet<double, 1>;
    const Jet t(knot[1] + u * (knot[2] - knot[1]), 0);
    const Eigen::Matrix<Jet, 3, 1> q = CatmullRom(p, knot, t);
    CurvePoint result;
    for (int i = 0; i < 3; ++i) {
      result.point[i] = q[i].a;
      result.tangent[i] = q[i].v[0];
    }
    return result;
  }

  std::vector<Eigen::Vector3d> points_, controls_;
  std::vector<double> knots_;
  std::vector<double> table_s_;
};

// cos and sin of an angle in degrees, exact at multiples of 90 degrees (so a
// nadir or level camera has exactly axis-aligned axes, not 6e-17 residues).
Eigen::Vector2d CosSinDeg(double deg) {
  const double quarter = deg / 90.0;
  if (std::abs(quarter) < 1e15 && quarter == std::round(quarter)) {
    const long k = ((static_cast<long>(std::round(quarter)) % 4) + 4) % 4;
    static constexpr double kCos[4] = {1, 0, -1, 0}, kSin[4] = {0, 1, 0, -1};
    return {kCos[k], kSin[k]};
  }
  return {std::cos(deg * kDegToRad), std::sin(deg * kDegToRad)};
}

void RequireFinite(double value, const char* name) {
  if (!std::isfinite(value)) throw InputError(std::string(name) + ": must be finite");
}

// The flight curve as a function of arc length, and its length.
struct Curve {
  double length = 0;
  std::function<CurvePoint(double)> at;
};

Curve MakeCurve(const FlightPathOptions& options) {
  Curve curve;
  switch (options.shape) {
    case FlightShape::kLine: {
      if (!options.from.allFinite() || !options.to.allFinite())
        throw InputError("line: from/to must be finite");
      RequireFinite(options.altitude, "altitude");
      const Eigen::Vector3d from(options.from.x(), options.from.y(), options.altitude);
      Eigen::Vector3d to(options.to.x(), options.to.y(), options.altitude);
      if (options.line_length != 0) {
        if (!(options.line_length > 0) || !std::isfinite(options.line_length)) {
          throw InputError("line length: must be > 0");
        }
        RequireFinite(options.line_heading_deg, "heading");
        const Eigen::Vector2d h = CosSinDeg(options.line_heading_deg);
        to = from + options.line_length * Eigen::Vector3d(h.x(), h.y(), 0);
      }
      curve.length = (to - from).norm();
      if (!(curve.length > 0)) throw InputError("line: from and to must differ");
      const Eigen::Vector3d direction = (to - from) / curve.length;
      curve.at = [from, direction, length = curve.length](double s) {
        s = std::clamp(s, 0.0, length);
        return CurvePoint{from + s * direction, direction};
      };
      break;
    }
    case FlightShape::kArc: {
      RequireFinite(options.altitude, "altitude");
      RequireFinite(options.arc_start_deg, "arc start");
      RequireFinite(options.arc_end_deg, "arc end");
      if (!options.arc_center.allFinite()) throw InputError("arc center: must be finite");
      if (!(options.arc_radius > 0) || !std::isfinite(options.arc_radius)) {
        throw InputError("arc radius: must be > 0");
      }
      const double start = options.arc_start_deg * kDegToRad;
      const double sweep = (options.arc_end_deg - options.arc_start_deg) * kDegToRad;
      if (sweep == 0) throw InputError("arc: start and end angles must differ");
      const double radius = options.arc_radius;
      const double sign = sweep > 0 ? 1.0 : -1.0;
      curve.length = std::abs(sweep) * radius;
      const Eigen::Vector2d center = options.arc_center;
      const double altitude = options.altitude;
      curve.at = [=, length = curve.length](double s) {
        s = std::clamp(s, 0.0, length);
        const double angle = start + sign * s / radius;
        const Eigen::Vector3d point(center.x() + radius * std::cos(angle),
                                    center.y() + radius * std::sin(angle), altitude);
        const Eigen::Vector3d tangent(-sign * std::sin(angle), sign * std::cos(angle), 0);
        return CurvePoint{point, tangent};
      };
      break;
    }
    case FlightShape::kWaypoints: {
      auto waypoints = std::make_shared<WaypointCurve>(options.waypoints);
      curve.length = waypoints->length();
      curve.at = [waypoints](double s) { return waypoints->At(s); };
      break;
    }
  }
  return curve;
}

}  // namespace

Intrinsics MakeIntrinsics(const ImageOptions& options) {
  limits::CheckRange(options.width, 1, limits::kMaxImageSide, "--width");
  limits::CheckRange(options.height, 1, limits::kMaxImageSide, "--height");
  Intrinsics in;
  if (options.focal_px > 0 && std::isfinite(options.focal_px)) {
    in.fx = options.focal_px;
  } else if (options.focal_px != 0) {
    throw InputError("focal: must be > 0 (or 0 to use the field of view)");
  } else {
    in.fx = FocalFromHorizontalFov(options.width, options.horizontal_fov_deg * kDegToRad);
  }
  in.fy = in.fx;
  in.cx = 0.5 * (options.width - 1);
  in.cy = 0.5 * (options.height - 1);
  return in;
}

double FlightPathLength(const FlightPathOptions& options) { return MakeCurve(options).length; }

std::vector<Eigen::Vector3d> FlightPathPoints(const FlightPathOptions& options,
                                              const std::vector<double>& s) {
  const Curve curve = MakeCurve(options);
  std::vector<Eigen::Vector3d> points;
  points.reserve(s.size());
  for (double si : s) points.push_back(curve.at(si).point);
  return points;
}

std::vector<Camera> GenerateFlightPath(const FlightPathOptions& options) {
  const Intrinsics intrinsics = MakeIntrinsics(options.image);
  RequireFinite(options.pitch_deg, "pitch");
  RequireFinite(options.heading_offset_deg, "heading offset");
  if (options.pitch_deg < -90 || options.pitch_deg > 90) {
    throw InputError("pitch: expected -90..90 degrees below the horizon, got " +
                     std::to_string(options.pitch_deg));
  }
  const Curve curve = MakeCurve(options);

  // Arc lengths of the frames.
  std::vector<double> s;
  if (options.frame_count > 0) {
    limits::CheckRange(options.frame_count, 1, limits::kMaxFrames, "--frames");
    const int n = options.frame_count;
    for (int i = 0; i < n; ++i) s.push_back(n == 1 ? 0.0 : curve.length * i / (n - 1));
  } else if (options.spacing > 0 && std::isfinite(options.spacing)) {
    const double count = std::floor(curve.length / options.spacing + 1e-9) + 1;
    if (count > static_cast<double>(limits::kMaxFrames)) {
      throw InputError("--spacing: gives more than " + std::to_string(limits::kMaxFrames) +
                       " frames");
    }
    for (int i = 0; i < static_cast<int>(count); ++i) s.push_back(i * options.spacing);
  } else {
    throw InputError("frames: give a frame count > 0 or a spacing > 0");
  }

  const Eigen::Vector2d pitch = CosSinDeg(options.pitch_deg);
  const Eigen::Vector2d offset = CosSinDeg(options.heading_offset_deg);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  std::vector<Camera> cameras;
  cameras.reserve(s.size());
  for (double si : s) {
    const CurvePoint p = curve.at(si);
    const Eigen::Vector2d horizontal = p.tangent.head<2>();
    if (!(horizontal.norm() > 1e-9 * p.tangent.norm())) {
      throw InputError("flight path: the path is vertical at arc length " + std::to_string(si) +
                       " m; the heading is undefined");
    }
    const Eigen::Vector2d d = horizontal.normalized();
    const Eigen::Vector2d h(offset.x() * d.x() - offset.y() * d.y(),
                            offset.y() * d.x() + offset.x() * d.y());
    const Eigen::Vector3d forward(h.x(), h.y(), 0);
    const Eigen::Vector3d z = pitch.x() * forward - pitch.y() * up;
    const Eigen::Vector3d x = forward.cross(up).normalized();
    const Eigen::Vector3d y = z.cross(x);
    Camera camera;
    camera.width = options.image.width;
    camera.height = options.image.height;
    camera.intrinsics = intrinsics;
    camera.world_from_cam.linear().col(0) = x;
    camera.world_from_cam.linear().col(1) = y;
    camera.world_from_cam.linear().col(2) = z;
    camera.world_from_cam.translation() = p.point;
    cameras.push_back(camera);
  }
  return cameras;
}

std::vector<Camera> GenerateTurntable(const TurntableOptions& options) {
  const Intrinsics intrinsics = MakeIntrinsics(options.image);
  if (!options.center.allFinite()) throw InputError("turntable center: must be finite");
  if (!options.axis.allFinite() || !(options.axis.norm() > 0)) {
    throw InputError("turntable axis: must be finite and non-zero");
  }
  if (!(options.radius > 0) || !std::isfinite(options.radius))
    throw InputError("radius: must be > 0");
  if (!(std::abs(options.elevation_deg) < 90)) {
    throw InputError("elevation: must be strictly between -90 and 90 degrees");
  }
  RequireFinite(options.start_deg, "start angle");
  RequireFinite(options.end_deg, "end angle");
  limits::CheckRange(options.frame_count, 1, limits::kMaxFrames, "--frames");

  const Eigen::Vector3d axis = options.axis.normalized();
  // Reference direction: the world axis least aligned with `axis`, made perpendicular.
  Eigen::Index least = 0;
  axis.cwiseAbs().minCoeff(&least);
  const Eigen::Vector3d e1 = (Eigen::Vector3d::Unit(least) - axis * axis[least]).normalized();
  const Eigen::Vector3d e2 = axis.cross(e1);

  const double range = options.end_deg - options.start_deg;
  const bool full_turn = std::abs(std::abs(range) - 360.0) < 1e-9;
  const int n = options.frame_count;
  const Eigen::Vector2d elevation = CosSinDeg(options.elevation_deg);
  std::vector<Camera> cameras;
  cameras.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double step = full_turn ? range / n : (n == 1 ? 0.0 : range / (n - 1));
    const Eigen::Vector2d angle = CosSinDeg(options.start_deg + i * step);
    const Eigen::Vector3d radial = angle.x() * e1 + angle.y() * e2;
    const Eigen::Vector3d center =
        options.center + options.radius * (elevation.x() * radial + elevation.y() * axis);
    Camera camera;
    camera.width = options.image.width;
    camera.height = options.image.height;
    camera.intrinsics = intrinsics;
    camera.world_from_cam = LookAt(center, options.center - center, axis);
    cameras.push_back(camera);
  }
  return cameras;
}

namespace {

nlohmann::json ImageJson(const ImageOptions& image) {
  return {{"width", image.width},
          {"height", image.height},
          {"focal_px", image.focal_px},
          {"horizontal_fov_deg", image.horizontal_fov_deg}};
}

nlohmann::json XyJson(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }

}  // namespace

Sequence MakeFlightPathSequence(const FlightPathOptions& options,
                                const std::filesystem::path& base_dir, bool with_depth) {
  Sequence sequence;
  sequence.kind = SequenceKind::kFlightPath;
  sequence.views = ViewsForCameras(GenerateFlightPath(options), base_dir, with_depth);
  nlohmann::json generator = {{"type", "flight_path"},
                              {"frame_count", options.frame_count},
                              {"spacing", options.spacing},
                              {"pitch_deg", options.pitch_deg},
                              {"heading_offset_deg", options.heading_offset_deg},
                              {"length", FlightPathLength(options)},
                              {"image", ImageJson(options.image)}};
  switch (options.shape) {
    case FlightShape::kLine:
      generator["shape"] = "line";
      generator["from"] = XyJson(options.from);
      generator["to"] = XyJson(options.to);
      if (options.line_length != 0) {
        generator["line_length"] = options.line_length;
        generator["line_heading_deg"] = options.line_heading_deg;
      }
      generator["altitude"] = options.altitude;
      break;
    case FlightShape::kArc:
      generator["shape"] = "arc";
      generator["arc_center"] = XyJson(options.arc_center);
      generator["arc_radius"] = options.arc_radius;
      generator["arc_start_deg"] = options.arc_start_deg;
      generator["arc_end_deg"] = options.arc_end_deg;
      generator["altitude"] = options.altitude;
      break;
    case FlightShape::kWaypoints: {
      generator["shape"] = "waypoints";
      nlohmann::json points = nlohmann::json::array();
      for (const auto& p : options.waypoints) points.push_back({p.x(), p.y(), p.z()});
      generator["waypoints"] = points;
      break;
    }
  }
  sequence.metadata["generator"] = generator;
  return sequence;
}

Sequence MakeTurntableSequence(const TurntableOptions& options,
                               const std::filesystem::path& base_dir, bool with_depth) {
  Sequence sequence;
  sequence.kind = SequenceKind::kTurntable;
  sequence.views = ViewsForCameras(GenerateTurntable(options), base_dir, with_depth);
  sequence.turntable = Turntable{options.center, options.axis.normalized()};
  sequence.metadata["generator"] = {
      {"type", "turntable"},
      {"center", {options.center.x(), options.center.y(), options.center.z()}},
      {"axis", {options.axis.x(), options.axis.y(), options.axis.z()}},
      {"radius", options.radius},
      {"elevation_deg", options.elevation_deg},
      {"start_deg", options.start_deg},
      {"end_deg", options.end_deg},
      {"frame_count", options.frame_count},
      {"image", ImageJson(options.image)}};
  return sequence;
}

}  // namespace rayspace::calib

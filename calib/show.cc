#include "calib/show.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "base/limits.h"
#include "calib/dominant_plane.h"
#include "io/image_io.h"

namespace rayspace::calib {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// Angle of the optical axis below the horizon (90 = nadir), degrees.
double PitchDeg(const Camera& camera) {
  const Eigen::Vector3d axis = OpticalAxis(camera);
  return std::asin(std::clamp(-axis.z(), -1.0, 1.0)) * kRadToDeg;
}

struct Range {
  double min = 1e300, max = -1e300;
  void Add(double v) {
    min = std::min(min, v);
    max = std::max(max, v);
  }
};

std::string Fixed(double value, int digits = 3) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << value;
  return out.str();
}

std::string RangeText(const Range& range, int digits = 3) {
  if (range.max - range.min <= 1e-12 * std::max(1.0, std::abs(range.max)))
    return Fixed(range.min, digits);
  return Fixed(range.min, digits) + " .. " + Fixed(range.max, digits);
}

}  // namespace

std::string SummarizeSequence(const Sequence& sequence) {
  std::ostringstream out;
  const auto& views = sequence.views;
  out << "kind: " << ToString(sequence.kind) << "\n";
  out << "views: " << views.size() << "\n";
  if (views.empty()) return out.str();

  std::map<std::pair<int, int>, int> sizes;
  Range fx, fy, pitch, x, y, z;
  int distorted = 0, with_depth = 0, with_mask = 0;
  double path_length = 0;
  for (size_t i = 0; i < views.size(); ++i) {
    const Camera& camera = views[i].camera;
    ++sizes[{camera.width, camera.height}];
    fx.Add(camera.intrinsics.fx);
    fy.Add(camera.intrinsics.fy);
    pitch.Add(PitchDeg(camera));
    const Eigen::Vector3d c = CameraCenter(camera);
    x.Add(c.x());
    y.Add(c.y());
    z.Add(c.z());
    if (!camera.intrinsics.distortion.empty()) {
      const auto& d = camera.intrinsics.distortion;
      if (std::any_of(d.begin(), d.end(), [](double k) { return k != 0; })) ++distorted;
    }
    if (views[i].depth) ++with_depth;
    if (views[i].mask) ++with_mask;
    if (i > 0) path_length += (c - CameraCenter(views[i - 1].camera)).norm();
  }
  out << "image sizes:";
  for (const auto& [size, count] : sizes)
    out << " " << size.first << "x" << size.second << " (" << count << ")";
  out << "\n";
  out << "focal length fx [px]: " << RangeText(fx, 2) << ", fy: " << RangeText(fy, 2) << "\n";
  const auto& first = views.front().camera;
  const double hfov = 2 * std::atan(0.5 * first.width / first.intrinsics.fx) * kRadToDeg;
  const double vfov = 2 * std::atan(0.5 * first.height / first.intrinsics.fy) * kRadToDeg;
  out << "field of view (first view) [deg]: " << Fixed(hfov, 1) << " x " << Fixed(vfov, 1) << "\n";
  out << "views with lens distortion: " << distorted << "\n";
  out << "camera centres [m]: x " << RangeText(x) << ", y " << RangeText(y) << ", z "
      << RangeText(z) << "\n";
  out << "path length (view to view) [m]: " << Fixed(path_length);
  if (views.size() > 1) out << ", mean spacing " << Fixed(path_length / (views.size() - 1));
  out << "\n";
  out << "look direction below horizon [deg]: " << RangeText(pitch, 1) << " (90 = nadir)\n";
  if (sequence.turntable) {
    const Turntable& t = *sequence.turntable;
    Range radius, miss;
    for (const View& view : views) {
      const Eigen::Vector3d c = CameraCenter(view.camera);
      const Eigen::Vector3d d = c - t.center;
      radius.Add((d - d.dot(t.axis) * t.axis).norm());
      // Distance from the turntable centre to the optical axis.
      const Eigen::Vector3d a = OpticalAxis(view.camera);
      miss.Add((-d - (-d).dot(a) * a).norm());
    }
    out << "turntable: centre (" << Fixed(t.center.x()) << ", " << Fixed(t.center.y()) << ", "
        << Fixed(t.center.z()) << "), axis (" << Fixed(t.axis.x()) << ", " << Fixed(t.axis.y())
        << ", " << Fixed(t.axis.z()) << "), radius " << RangeText(radius)
        << ", optical axis to centre " << RangeText(miss, 6) << "\n";
  }
  out << "depth maps: " << with_depth << ", masks: " << with_mask << "\n";
  // The dominant plane (the default proxy plane of render), from the depth maps
  // if they can be read, else from the cameras.
  bool depth_readable = with_depth > 0;
  for (const View& view : views) {
    std::error_code error;
    if (view.depth && !std::filesystem::exists(*view.depth, error)) depth_readable = false;
  }
  const PlaneEstimate plane = EstimateDominantPlane(sequence, depth_readable);
  const glc::Plane& p = plane.plane;
  out << "dominant plane: point (" << Fixed(p.point.x()) << ", " << Fixed(p.point.y()) << ", "
      << Fixed(p.point.z()) << "), normal (" << Fixed(p.normal.x()) << ", " << Fixed(p.normal.y())
      << ", " << Fixed(p.normal.z()) << "), " << plane.note << "\n";
  const std::string warning = LookingAlongWarning(sequence, plane.plane, "the dominant plane");
  if (!warning.empty()) out << "warning: " << warning << "\n";
  out << "first image: " << views.front().image.string() << "\n";
  return out.str();
}

cv::Mat PlotSequence(const Sequence& sequence, const PlotOptions& options) {
  if (sequence.views.empty()) throw InputError("plot: the sequence has no views");
  limits::CheckRange(options.panel_size, 100, limits::kMaxPlotPanel, "--panel-size");
  const auto& views = sequence.views;

  // Side view direction: the principal horizontal direction of the centres.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const View& view : views) mean += CameraCenter(view.camera).head<2>();
  mean /= views.size();
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  Range extent_x, extent_y, extent_z;
  for (const View& view : views) {
    const Eigen::Vector3d c = CameraCenter(view.camera);
    const Eigen::Vector2d d = c.head<2>() - mean;
    scatter += d * d.transpose();
    extent_x.Add(c.x());
    extent_y.Add(c.y());
    extent_z.Add(c.z());
  }
  Eigen::Vector2d side_axis(1, 0);
  if (scatter.trace() > 0) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(scatter);
    side_axis = solver.eigenvectors().col(1);
    if (side_axis.x() + 1e-9 * side_axis.y() < 0) side_axis = -side_axis;  // deterministic sign
  }
  const double extent = std::max(
      {extent_x.max - extent_x.min, extent_y.max - extent_y.min, extent_z.max - extent_z.min});
  const double depth =
      options.frustum_depth > 0 ? options.frustum_depth : (extent > 0 ? 0.08 * extent : 1.0);

  // Frusta: centre and the four image-corner points at `depth` along the axis.
  struct Frustum {
    Eigen::Vector3d center;
    std::vector<Eigen::Vector3d> corners;  // top-left, top-right, bottom-right, bottom-left
    double t;                              // 0 first view .. 1 last view
  };
  std::vector<Frustum> frusta;
  const size_t stride = std::max<size_t>(
      1, (views.size() + options.max_frusta - 1) / std::max(1, options.max_frusta));
  for (size_t i = 0; i < views.size(); ++i) {
    const Camera& camera = views[i].camera;
    Frustum f;
    f.center = CameraCenter(camera);
    f.t = views.size() > 1 ? double(i) / (views.size() - 1) : 0.0;
    if (i % stride == 0 || i + 1 == views.size()) {
      const double w = camera.width - 0.5, h = camera.height - 0.5;
      for (const Eigen::Vector2d& pixel : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(w, -0.5),
                                           Eigen::Vector2d(w, h), Eigen::Vector2d(-0.5, h)}) {
        const auto xy = PixelToNormalized(camera.intrinsics, pixel);
        if (!xy) break;
        f.corners.push_back(camera.world_from_cam *
                            (depth * Eigen::Vector3d(xy->x(), xy->y(), 1.0)));
      }
      if (f.corners.size() != 4) f.corners.clear();
    }
    frusta.push_back(std::move(f));
  }

  // Panel coordinates: top (x, y), side (side_axis . xy, z).
  const auto top = [](const Eigen::Vector3d& p) { return Eigen::Vector2d(p.x(), p.y()); };
  const auto side = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector2d(side_axis.dot(p.head<2>()), p.z());
  };
  const int size = options.panel_size;
  cv::Mat image(size, 2 * size, CV_8UC3, cv::Scalar(255, 255, 255));
  const int margin = 40;

  const auto draw_panel = [&](int panel, const auto& project, const std::string& title) {
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    const auto include = [&](const Eigen::Vector3d& p) {
      lo = lo.cwiseMin(project(p));
      hi = hi.cwiseMax(project(p));
    };
    for (const Frustum& f : frusta) {
      include(f.center);
      for (const auto& c : f.corners) include(c);
    }
    if (sequence.turntable) include(sequence.turntable->center);
    const double span = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-9});
    const double scale = (size - 2.0 * margin) / span;
    const Eigen::Vector2d middle = 0.5 * (lo + hi);
    const auto to_px = [&](const Eigen::Vector3d& p) {
      const Eigen::Vector2d q = project(p);
      return cv::Point2d(panel * size + 0.5 * size + (q.x() - middle.x()) * scale,
                         0.5 * size - (q.y() - middle.y()) * scale);  // y up on screen
    };
    const auto colour = [](double t) {  // RGB: blue -> red
      return cv::Scalar(30 + 225 * t, 90 * (1 - t) + 40 * t, 255 * (1 - t) + 30 * t);
    };
    const auto to_int = [](const cv::Point2d& p) {
      return cv::Point(static_cast<int>(std::lround(p.x * 16)),
                       static_cast<int>(std::lround(p.y * 16)));
    };
    const auto line = [&](const cv::Point2d& a, const cv::Point2d& b, const cv::Scalar& c,
                          int thickness) {
      cv::line(image, to_int(a), to_int(b), c, thickness, cv::LINE_AA, 4);
    };
    // Path.
    for (size_t i = 1; i < frusta.size(); ++i) {
      line(to_px(frusta[i - 1].center), to_px(frusta[i].center), cv::Scalar(170, 170, 170), 1);
    }
    for (const Frustum& f : frusta) {
      const cv::Scalar c = colour(f.t);
      if (!f.corners.empty()) {
        for (int k = 0; k < 4; ++k) {
          line(to_px(f.center), to_px(f.corners[k]), c, 1);
          line(to_px(f.corners[k]), to_px(f.corners[(k + 1) % 4]), c,
               k == 0 ? 2 : 1);  // thick = image top
        }
      }
      cv::circle(image, to_int(to_px(f.center)), 2 * 16, c, cv::FILLED, cv::LINE_AA, 4);
    }
    if (sequence.turntable) {
      const cv::Point2d c = to_px(sequence.turntable->center);
      line(c + cv::Point2d(-6, 0), c + cv::Point2d(6, 0), cv::Scalar(0, 0, 0), 1);
      line(c + cv::Point2d(0, -6), c + cv::Point2d(0, 6), cv::Scalar(0, 0, 0), 1);
    }
    cv::putText(image, title, cv::Point(panel * size + 10, 22), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    const std::string scale_text = "1 px = " + Fixed(1.0 / scale, 3) + " m";
    cv::putText(image, scale_text, cv::Point(panel * size + 10, size - 12),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(80, 80, 80), 1, cv::LINE_AA);
  };
  draw_panel(0, top, "top: x right, y up");
  draw_panel(
      1, side,
      "side: (" + Fixed(side_axis.x(), 2) + ", " + Fixed(side_axis.y(), 2) + ") right, z up");
  cv::line(image, cv::Point(size, 0), cv::Point(size, size), cv::Scalar(200, 200, 200), 1);
  return image;
}

void WriteSequencePlot(const Sequence& sequence, const std::filesystem::path& png,
                       const PlotOptions& options) {
  io::WriteImage(png, PlotSequence(sequence, options), io::PixelType::kUint8);
}

}  // namespace rayspace::calib

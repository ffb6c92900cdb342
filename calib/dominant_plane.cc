#include "calib/dominant_plane.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "base/error.h"
#include "io/image_io.h"

namespace rayspace::calib {
namespace {

constexpr int kMaxDepthViews = 8;
constexpr int kGrid = 32;
constexpr int kTriples = 256;

// Least-squares plane through points (smallest principal axis of the scatter).
glc::Plane FitPlane(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) scatter += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  return {mean, solver.eigenvectors().col(0).normalized()};
}

Eigen::Vector3d MeanCenter(const Sequence& sequence) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const View& view : sequence.views) sum += CameraCenter(view.camera);
  return sum / static_cast<double>(sequence.views.size());
}

// Orients the normal towards the cameras.
glc::Plane FacingCameras(glc::Plane plane, const Sequence& sequence) {
  if (glc::SignedDistance(plane, MeanCenter(sequence)) < 0) plane.normal = -plane.normal;
  return plane;
}

std::string Format(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out.precision(4);
  out << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return out.str();
}

// World points of the depth maps of up to kMaxDepthViews views; the median depth.
std::vector<Eigen::Vector3d> DepthPoints(const Sequence& sequence, double* median_depth) {
  std::vector<int> with_depth;
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    if (sequence.views[i].depth) with_depth.push_back(static_cast<int>(i));
  }
  std::vector<Eigen::Vector3d> points;
  std::vector<double> depths;
  const int count = std::min<int>(kMaxDepthViews, static_cast<int>(with_depth.size()));
  for (int j = 0; j < count; ++j) {
    const size_t pick =
        count == 1 ? 0 : static_cast<size_t>(j) * (with_depth.size() - 1) / (count - 1);
    const View& view = sequence.views[with_depth[pick]];
    const cv::Mat depth = io::ReadImage(*view.depth, io::PixelType::kFloat);
    const Eigen::Vector3d axis = OpticalAxis(view.camera);
    for (int gy = 0; gy < kGrid; ++gy) {
      for (int gx = 0; gx < kGrid; ++gx) {
        const int x = std::min(depth.cols - 1, (2 * gx + 1) * depth.cols / (2 * kGrid));
        const int y = std::min(depth.rows - 1, (2 * gy + 1) * depth.rows / (2 * kGrid));
        const float z = depth.ptr<float>(y)[x * depth.channels()];
        if (!(z > 0) || !std::isfinite(z)) continue;
        const auto ray = TryPixelToRay(view.camera, Eigen::Vector2d(x, y));
        if (!ray) continue;
        const double along = ray->direction.dot(axis);
        if (!(along > 1e-6)) continue;
        points.push_back(ray->origin + (z / along) * ray->direction);
        depths.push_back(z);
      }
    }
  }
  if (!depths.empty()) {
    std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
    *median_depth = depths[depths.size() / 2];
  }
  return points;
}

std::vector<Eigen::Vector3d> Inliers(const std::vector<Eigen::Vector3d>& points,
                                     const glc::Plane& plane, double threshold) {
  std::vector<Eigen::Vector3d> inliers;
  for (const auto& p : points) {
    if (std::abs(glc::SignedDistance(plane, p)) <= threshold) inliers.push_back(p);
  }
  return inliers;
}

// RANSAC over deterministic pseudo-random triples (inlier distance 1% of
// `median_depth`), then least squares; none if fewer than 20% of the points are
// inliers.
std::optional<PlaneEstimate> FitToPoints(const std::vector<Eigen::Vector3d>& points,
                                         double median_depth, const Sequence& sequence) {
  if (points.size() < 3 || !(median_depth > 0)) return std::nullopt;
  const double threshold = 0.01 * median_depth;
  uint64_t state = 0x9e3779b97f4a7c15ull;
  auto next = [&](size_t n) {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return static_cast<size_t>(state % n);
  };
  glc::Plane best;
  size_t best_count = 0;
  for (int k = 0; k < kTriples; ++k) {
    const Eigen::Vector3d& a = points[next(points.size())];
    const Eigen::Vector3d& b = points[next(points.size())];
    const Eigen::Vector3d& c = points[next(points.size())];
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    if (!(normal.norm() > 1e-12 * (b - a).squaredNorm())) continue;
    const glc::Plane candidate{a, normal.normalized()};
    size_t count = 0;
    for (const auto& p : points) count += std::abs(glc::SignedDistance(candidate, p)) <= threshold;
    if (count > best_count) {
      best_count = count;
      best = candidate;
    }
  }
  if (best_count < 3) return std::nullopt;
  // Least squares on the inliers with a shrinking band (1/4, 1/16 of the
  // threshold): surfaces just above the plane do not tilt it.
  for (const double band : {1.0, 0.25, 0.0625}) {
    const auto inliers = Inliers(points, best, band * threshold);
    if (inliers.size() < 3) break;
    best = FitPlane(inliers);
  }
  best_count = Inliers(points, best, threshold).size();
  const double fraction = static_cast<double>(best_count) / static_cast<double>(points.size());
  if (fraction < 0.2) return std::nullopt;
  PlaneEstimate estimate;
  estimate.plane = FacingCameras(best, sequence);
  estimate.inlier_fraction = fraction;
  return estimate;
}

// FitToPoints with the estimate's source and a note: "fitted to N <what> (P% within
// 1% of their median depth)".
std::optional<PlaneEstimate> FitNamed(const std::vector<Eigen::Vector3d>& points,
                                      double median_depth, const Sequence& sequence,
                                      const std::string& source, const std::string& what) {
  std::optional<PlaneEstimate> estimate = FitToPoints(points, median_depth, sequence);
  if (!estimate) return std::nullopt;
  estimate->source = source;
  std::ostringstream note;
  note << "fitted to " << points.size() << " " << what << " ("
       << std::lround(100 * estimate->inlier_fraction) << "% within 1% of their median depth)";
  estimate->note = note.str();
  return estimate;
}

std::optional<PlaneEstimate> FromDepth(const Sequence& sequence) {
  double median_depth = 0;
  const std::vector<Eigen::Vector3d> points = DepthPoints(sequence, &median_depth);
  return FitNamed(points, median_depth, sequence, "depth_maps", "depth-map points");
}

// The sequence's sparse points; their depth is the distance from the nearest
// camera centre.
std::optional<PlaneEstimate> FromSparsePoints(const Sequence& sequence) {
  const std::vector<Eigen::Vector3d>& points = sequence.sparse_points;
  if (points.size() < 3) return std::nullopt;
  std::vector<Eigen::Vector3d> centres;
  centres.reserve(sequence.views.size());
  for (const View& view : sequence.views) centres.push_back(CameraCenter(view.camera));
  std::vector<double> depths;
  depths.reserve(points.size());
  for (const Eigen::Vector3d& p : points) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& c : centres) nearest = std::min(nearest, (p - c).squaredNorm());
    depths.push_back(std::sqrt(nearest));
  }
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  return FitNamed(points, depths[depths.size() / 2], sequence, "sparse_points", "sparse points");
}

// The point nearest to all optical axes, if well conditioned and in front of all views.
std::optional<Eigen::Vector3d> Convergence(const Sequence& sequence) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const View& view : sequence.views) {
    const Eigen::Vector3d d = OpticalAxis(view.camera);
    const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - d * d.transpose();
    a += projector;
    b += projector * CameraCenter(view.camera);
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(a);
  const Eigen::Vector3d values = solver.eigenvalues();
  // Parallel axes make the system singular in their direction.
  if (!(values(0) > 0.05 * values(2))) return std::nullopt;
  const Eigen::Vector3d point = a.ldlt().solve(b);
  for (const View& view : sequence.views) {
    if (!(OpticalAxis(view.camera).dot(point - CameraCenter(view.camera)) > 0)) return std::nullopt;
  }
  return point;
}

}  // namespace

std::optional<double> PlaneFlatness(const Sequence& sequence, const glc::Plane& plane) {
  double median_depth = 0;
  const std::vector<Eigen::Vector3d> points = DepthPoints(sequence, &median_depth);
  if (points.empty() || !(median_depth > 0)) return std::nullopt;
  std::vector<double> distances;
  distances.reserve(points.size());
  for (const auto& p : points) distances.push_back(std::abs(glc::SignedDistance(plane, p)));
  const size_t p99 = std::min(distances.size() - 1, distances.size() * 99 / 100);
  std::nth_element(distances.begin(), distances.begin() + static_cast<std::ptrdiff_t>(p99),
                   distances.end());
  return distances[p99] / median_depth;
}

PlaneEstimate EstimateDominantPlane(const Sequence& sequence, bool use_scene_points) {
  if (sequence.views.empty()) throw InputError("dominant plane: the sequence has no views");
  if (use_scene_points) {
    if (auto estimate = FromDepth(sequence)) return *estimate;
    if (auto estimate = FromSparsePoints(sequence)) return *estimate;
  }

  Eigen::Vector3d mean_axis = Eigen::Vector3d::Zero();
  for (const View& view : sequence.views) mean_axis += OpticalAxis(view.camera);
  mean_axis /= static_cast<double>(sequence.views.size());
  const std::optional<Eigen::Vector3d> converge = Convergence(sequence);
  PlaneEstimate estimate;
  const bool have_depth =
      use_scene_points && std::any_of(sequence.views.begin(), sequence.views.end(),
                                      [](const View& v) { return v.depth.has_value(); });
  const std::string prefix = have_depth ? "the depth maps show no dominant plane; " : "";

  if (mean_axis.norm() >= 0.5) {
    estimate.source = "cameras";
    const Eigen::Vector3d normal = -mean_axis.normalized();
    bool origin_in_front = true;
    for (const View& view : sequence.views) {
      const Eigen::Vector3d c = CameraCenter(view.camera);
      const Eigen::Vector3d axis = OpticalAxis(view.camera);
      // The view looks at the plane through the origin from its front side.
      if (!(normal.dot(c) > 1e-9 * std::max(1.0, c.norm())) || !(axis.dot(normal) < 0)) {
        origin_in_front = false;
      }
    }
    if (converge) {
      estimate.plane = {*converge, normal};
      estimate.note =
          prefix +
          "facing the mean viewing direction, through the point the optical axes converge to";
    } else if (origin_in_front) {
      estimate.plane = {Eigen::Vector3d::Zero(), normal};
      estimate.note = prefix + "facing the mean viewing direction, through the world origin";
    } else {
      // Two-thirds overlap between consecutive views: baseline = D * width / (3 fx).
      std::vector<double> baselines;
      for (size_t i = 1; i < sequence.views.size(); ++i) {
        baselines.push_back(
            (CameraCenter(sequence.views[i].camera) - CameraCenter(sequence.views[i - 1].camera))
                .norm());
      }
      double baseline = 1;
      if (!baselines.empty()) {
        std::nth_element(baselines.begin(), baselines.begin() + baselines.size() / 2,
                         baselines.end());
        baseline = std::max(baselines[baselines.size() / 2], 1e-9);
      }
      const Camera& camera = sequence.views.front().camera;
      const double distance = 3 * baseline * camera.intrinsics.fx / camera.width;
      estimate.plane = {MeanCenter(sequence) - distance * normal, normal};
      estimate.note = prefix +
                      "facing the mean viewing direction; its distance is guessed from a "
                      "two-thirds overlap of consecutive views (give radiance.plane or depth maps)";
    }
    return estimate;
  }

  estimate.source = "turntable";
  Eigen::Vector3d axis;
  Eigen::Vector3d point;
  if (sequence.turntable) {
    axis = sequence.turntable->axis.normalized();
    point = sequence.turntable->center;
  } else {
    std::vector<Eigen::Vector3d> centers;
    for (const View& view : sequence.views) centers.push_back(CameraCenter(view.camera));
    axis = centers.size() >= 3 ? FitPlane(centers).normal : Eigen::Vector3d(mean_axis);
    if (!(axis.norm() > 0)) axis = Eigen::Vector3d::UnitZ();
    axis.normalize();
    point = converge.value_or(MeanCenter(sequence));
  }
  estimate.plane = {point, axis};
  if (glc::SignedDistance(estimate.plane, MeanCenter(sequence)) < 0) estimate.plane.normal = -axis;
  estimate.note =
      prefix +
      "the views look from all around: the plane through the centre, across the axis of rotation";
  return estimate;
}

std::vector<int> ViewsLookingAlong(const Sequence& sequence, const glc::Plane& plane,
                                   double max_angle_deg) {
  const double limit = std::sin(max_angle_deg * std::numbers::pi / 180);
  std::vector<int> views;
  const Eigen::Vector3d normal = plane.normal.normalized();
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    if (std::abs(OpticalAxis(sequence.views[i].camera).dot(normal)) < limit) {
      views.push_back(static_cast<int>(i));
    }
  }
  return views;
}

std::string LookingAlongWarning(const Sequence& sequence, const glc::Plane& plane,
                                const std::string& what) {
  const std::vector<int> along = ViewsLookingAlong(sequence, plane);
  if (along.empty()) return {};
  std::ostringstream out;
  out << along.size() << " of " << sequence.views.size() << " views (the first \""
      << sequence.views[along.front()].id << "\") look along " << what << " (point "
      << Format(plane.point) << ", normal " << Format(plane.normal)
      << ") within 15 degrees: a plane proxy meets their rays at grazing angles; give depth "
         "maps or another plane";
  return out.str();
}

}  // namespace rayspace::calib

#include "glc/ray.h"

#include <cmath>
#include <sstream>

#include "base/error.h"

namespace rayspace::glc {

TwoPlaneFrame MakeTwoPlaneFrame(const Eigen::Vector3d& normal,
                                const Eigen::Vector3d& origin_in_world, double spacing) {
  const double length = normal.norm();
  if (!std::isfinite(length) || length == 0.0) {
    throw InputError("plane normal must be a finite non-zero vector");
  }
  if (!origin_in_world.allFinite()) throw InputError("frame origin must be finite");
  if (!(spacing > 0.0) || !std::isfinite(spacing)) {
    throw InputError("plane spacing must be a finite positive number");
  }
  const Eigen::Vector3d z = normal / length;
  // In-plane x axis: the world axis least aligned with the normal, made orthogonal.
  int least = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(z(i)) < std::abs(z(least))) least = i;
  }
  const Eigen::Vector3d helper = Eigen::Vector3d::Unit(least);
  const Eigen::Vector3d x = (helper - helper.dot(z) * z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  TwoPlaneFrame frame;
  Eigen::Matrix3d rotation;
  rotation.col(0) = x;
  rotation.col(1) = y;
  rotation.col(2) = z;
  frame.world_from_frame = Eigen::Isometry3d::Identity();
  frame.world_from_frame.linear() = rotation;
  frame.world_from_frame.translation() = origin_in_world;
  frame.spacing = spacing;
  return frame;
}

Eigen::Vector3d FrameFromWorld(const TwoPlaneFrame& frame, const Eigen::Vector3d& p_world) {
  return frame.world_from_frame.linear().transpose() *
         (p_world - frame.world_from_frame.translation()) / frame.spacing;
}

Eigen::Vector3d WorldFromFrame(const TwoPlaneFrame& frame, const Eigen::Vector3d& p_frame) {
  return frame.world_from_frame.linear() * (p_frame * frame.spacing) +
         frame.world_from_frame.translation();
}

std::optional<Eigen::Vector4d> TryToTwoPlane(const TwoPlaneFrame& frame, const Ray& ray) {
  if (!ray.origin.allFinite() || !ray.direction.allFinite()) return std::nullopt;
  const double length = ray.direction.norm();
  if (!(length > 0.0) || !std::isfinite(length)) return std::nullopt;
  const Eigen::Vector3d o = FrameFromWorld(frame, ray.origin);
  const Eigen::Vector3d d = frame.world_from_frame.linear().transpose() * ray.direction;
  if (!(std::abs(d.z()) >= kMinNormalCosine * length)) return std::nullopt;
  const Eigen::Vector2d slope(d.x() / d.z(), d.y() / d.z());
  // Point at frame depth 0, and at depth 1.
  const Eigen::Vector2d uv = o.head<2>() - o.z() * slope;
  const Eigen::Vector2d st = uv + slope;
  return Eigen::Vector4d(st.x(), st.y(), uv.x(), uv.y());
}

Eigen::Vector4d ToTwoPlane(const TwoPlaneFrame& frame, const Ray& ray) {
  std::optional<Eigen::Vector4d> stuv = TryToTwoPlane(frame, ray);
  if (!stuv) {
    if (!ray.origin.allFinite() || !ray.direction.allFinite()) {
      throw InputError("ray has non-finite coordinates");
    }
    if (ray.direction.norm() == 0.0) throw InputError("ray direction is zero");
    const Eigen::Vector3d normal = frame.world_from_frame.linear().col(2);
    const double cosine = std::abs(ray.direction.normalized().dot(normal));
    std::ostringstream message;
    message << "ray is (nearly) parallel to the two-plane parametrization's planes (|cos| = "
            << cosine << " to the normal, need >= " << kMinNormalCosine << ")";
    throw InputError(message.str());
  }
  return *stuv;
}

Ray FromTwoPlane(const TwoPlaneFrame& frame, const Eigen::Vector4d& stuv) {
  const Eigen::Vector3d uv_point(stuv(2), stuv(3), 0.0);
  const Eigen::Vector3d st_point(stuv(0), stuv(1), 1.0);
  Ray ray;
  ray.origin = WorldFromFrame(frame, uv_point);
  ray.direction = frame.world_from_frame.linear() * ((st_point - uv_point) * frame.spacing);
  return ray;
}

}  // namespace rayspace::glc

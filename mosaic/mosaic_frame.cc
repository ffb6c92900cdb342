#include "mosaic/mosaic_frame.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "base/error.h"
#include "glc/plane.h"
#include "mosaic/polygon.h"

namespace rayspace::mosaic {
namespace {

// Conformality residual of the affine map from the generators' pixels to their
// rays' points on the plane at unit distance along `normal` from the common
// centre: (|L e1|^2 - |L e2|^2, L e1 . L e2) / |L|^2 for its linear part L; zero
// when the pixel grid is a square-pixel, zero-skew camera whose image plane is
// normal to `normal`. None if a generator does not point into the normal's side.
std::optional<Eigen::Vector2d> Conformality(const std::array<GlcGenerator, 3>& generators,
                                            const Eigen::Vector3d& normal) {
  Eigen::Vector3d e1, e2;
  glc::PlaneBasis(normal, &e1, &e2);
  Eigen::Matrix<double, 2, 3> plane_points;
  Eigen::Matrix3d pixels;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d d = generators[i].direction.normalized();
    const double along = d.dot(normal);
    if (!(along > 0.1)) return std::nullopt;
    const Eigen::Vector3d q = d / along;
    plane_points.col(i) << e1.dot(q), e2.dot(q);
    pixels.col(i) << generators[i].pixel, 1.0;
  }
  const Eigen::Matrix2d l = (plane_points * pixels.inverse()).leftCols<2>();
  const double scale = l.squaredNorm();
  if (!(scale > 0)) return std::nullopt;
  return Eigen::Vector2d((l.col(0).squaredNorm() - l.col(1).squaredNorm()) / scale,
                         l.col(0).dot(l.col(1)) / scale);
}

// The point where the three generator rays meet, if they do (to 1e-9 of the scale).
bool GeneratorsMeet(const std::array<GlcGenerator, 3>& generators) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double scale = 0;
  for (const auto& g : generators) {
    const Eigen::Vector3d d = g.direction.normalized();
    const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - d * d.transpose();
    a += projector;
    b += projector * g.origin;
    scale = std::max(scale, g.origin.norm());
  }
  for (const auto& g : generators)
    scale = std::max(scale, (g.origin - generators[0].origin).norm());
  const Eigen::Vector3d point = a.completeOrthogonalDecomposition().solve(b);
  for (const auto& g : generators) {
    const Eigen::Vector3d d = g.direction.normalized();
    const Eigen::Vector3d offset = point - g.origin;
    if ((offset - offset.dot(d) * d).norm() > 1e-9 * std::max(1.0, scale)) return false;
  }
  return true;
}

// The image-plane normal of a pinhole GLC given by three generators: the normal
// in which its pixels are square (Newton on the two conformality residuals from
// the mean generator direction). None if it does not converge.
std::optional<Eigen::Vector3d> PinholeNormal(const std::array<GlcGenerator, 3>& generators,
                                             const Eigen::Vector3d& start) {
  Eigen::Vector3d u, v;
  glc::PlaneBasis(start, &u, &v);
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  auto normal_at = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector3d(start + p.x() * u + p.y() * v).normalized();
  };
  for (int iteration = 0; iteration < 50; ++iteration) {
    const auto r = Conformality(generators, normal_at(x));
    if (!r) return std::nullopt;
    if (r->norm() < 1e-13) return normal_at(x);
    Eigen::Matrix2d jacobian;
    constexpr double kStep = 1e-7;
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d dx = x;
      dx(k) += kStep;
      const auto rk = Conformality(generators, normal_at(dx));
      if (!rk) return std::nullopt;
      jacobian.col(k) = (*rk - *r) / kStep;
    }
    const Eigen::Vector2d step = jacobian.fullPivLu().solve(-*r);
    if (!step.allFinite()) return std::nullopt;
    x += step.norm() > 0.5 ? Eigen::Vector2d(step * (0.5 / step.norm())) : step;
  }
  const auto r = Conformality(generators, normal_at(x));
  if (r && r->norm() < 1e-9) return normal_at(x);
  return std::nullopt;
}

Eigen::Vector3d MeanDirection(const std::vector<glc::Ray>& rays) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& ray : rays) sum += ray.direction.normalized();
  return sum;
}

}  // namespace

Eigen::Vector3d PreferredNormal(const Fragment& fragment) {
  if (IsCameraKind(fragment.kind)) return calib::OpticalAxis(fragment.camera);
  const Eigen::Vector3d mean = MeanDirection(RepresentativeRays(fragment));
  if (!(mean.norm() > 0)) return mean;
  if (fragment.kind == FragmentKind::kGlc && GeneratorsMeet(fragment.generators)) {
    if (auto normal = PinholeNormal(fragment.generators, mean.normalized())) return *normal;
  }
  return mean.normalized();
}

glc::TwoPlaneFrame ChooseFrame(const Layout& layout, const std::vector<Fragment>& fragments) {
  std::vector<std::vector<glc::Ray>> rays(fragments.size());
  size_t count = 0;
  for (size_t i = 0; i < fragments.size(); ++i) {
    rays[i] = RepresentativeRays(fragments[i]);
    count += rays[i].size();
  }
  if (count == 0) throw InputError(layout.where + ": fragments: no usable rays");

  glc::TwoPlaneFrame frame;
  if (layout.frame) {
    frame =
        glc::MakeTwoPlaneFrame(layout.frame->normal, layout.frame->origin, layout.frame->spacing);
  } else {
    Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
    double weight_sum = 0;
    Eigen::Vector3d origin_sum = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < fragments.size(); ++i) {
      const Fragment& f = fragments[i];
      const double area =
          std::abs(f.output_from_fragment.linear().determinant() * PolygonArea(f.crop));
      const double weight = area > 0 ? area : 1.0;
      normal_sum += weight * PreferredNormal(f);
      weight_sum += weight;
      for (const auto& ray : rays[i]) origin_sum += ray.origin;
    }
    // The fragments must agree on a hemisphere; a mean normal much shorter than
    // the weights means they look every which way (e.g. a full turntable).
    if (normal_sum.norm() < 0.1 * weight_sum) {
      throw InputError(layout.where +
                       ": the fragments' rays point in too many directions for one two-plane "
                       "frame; give an explicit \"frame\" or use fewer fragments");
    }
    const Eigen::Vector3d normal = normal_sum.normalized();
    const Eigen::Vector3d origin = origin_sum / static_cast<double>(count);
    double spread2 = 0;
    for (const auto& list : rays) {
      for (const auto& ray : list) spread2 += (ray.origin - origin).squaredNorm();
    }
    const double spread = std::sqrt(spread2 / static_cast<double>(count));
    double spacing = 1.0;
    const double to_plane =
        layout.radiance.plane ? glc::PlaneRayParameter(*layout.radiance.plane, origin, normal) : -1;
    if (to_plane > 1e-9 * std::max(1.0, origin.norm())) {
      spacing = to_plane;
    } else if (spread > 1e-9 * std::max(1.0, origin.norm())) {
      spacing = spread;
    }
    frame = glc::MakeTwoPlaneFrame(normal, origin, spacing);
  }

  const Eigen::Vector3d normal = frame.world_from_frame.linear().col(2);
  const double min_cos = std::cos(kMaxRayAngleDeg * std::numbers::pi / 180.0);
  for (size_t i = 0; i < fragments.size(); ++i) {
    for (const auto& ray : rays[i]) {
      const double cosine = ray.direction.normalized().dot(normal);
      if (cosine < min_cos) {
        std::ostringstream message;
        message << layout.where << ": fragments[" << i << "]: a ray of this fragment makes "
                << std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / std::numbers::pi
                << " degrees with the mosaic frame's normal (" << normal.transpose() << "; at most "
                << kMaxRayAngleDeg
                << " allowed): its rays cannot share one two-plane frame with the others";
        throw InputError(message.str());
      }
    }
  }
  return frame;
}

}  // namespace rayspace::mosaic

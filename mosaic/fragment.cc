#include "mosaic/fragment.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "base/error.h"
#include "mosaic/polygon.h"

namespace rayspace::mosaic {
namespace {

const calib::View* FindView(const calib::Sequence& sequence, const std::string& id, int* index) {
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    if (sequence.views[i].id == id) {
      *index = static_cast<int>(i);
      return &sequence.views[i];
    }
  }
  return nullptr;
}

}  // namespace

Fragment ResolveFragment(const Layout& layout, size_t index, const calib::Sequence& sequence) {
  RAYSPACE_CHECK(index < layout.fragments.size());
  const FragmentSpec& spec = layout.fragments[index];
  const std::string where = layout.where + ": fragments[" + std::to_string(index) + "]";
  const std::string source_where = where + ".source." + std::string(ToString(spec.kind));
  Fragment fragment;
  std::function<glc::Ray(const Eigen::Vector2d&)> world_ray;  // kPushbroom, kXslit
  fragment.name = spec.name;
  fragment.kind = spec.kind;
  fragment.output_from_fragment = spec.output_from_fragment;

  auto find = [&](const std::string& id, const std::string& field, int* view_index) {
    const calib::View* view = FindView(sequence, id, view_index);
    if (view == nullptr) {
      throw InputError(field + ": unknown view \"" + id + "\" (the sequence " +
                       layout.sequence.string() + " has " + std::to_string(sequence.views.size()) +
                       " views" +
                       (sequence.views.empty() ? std::string()
                                               : ", ids \"" + sequence.views.front().id +
                                                     "\" .. \"" + sequence.views.back().id + "\"") +
                       ")");
    }
    return view;
  };

  switch (spec.kind) {
    case FragmentKind::kView: {
      const calib::View* view = find(spec.view, where + ".source.view", &fragment.view_index);
      fragment.camera = view->camera;
      fragment.width = view->camera.width;
      fragment.height = view->camera.height;
      break;
    }
    case FragmentKind::kPushbroom:
    case FragmentKind::kXslit: {
      int from_index = -1, to_index = -1;
      const calib::View* from = find(spec.from_view, source_where + ".from_view", &from_index);
      const calib::View* to = find(spec.to_view, source_where + ".to_view", &to_index);
      const Eigen::Vector3d c0 = calib::CameraCenter(from->camera);
      const Eigen::Vector3d c1 = calib::CameraCenter(to->camera);
      const Eigen::Vector3d d0 = calib::OpticalAxis(from->camera);
      const Eigen::Vector3d flight = c1 - c0;
      if (flight.norm() < 1e-9 * std::max(1.0, c0.norm())) {
        throw InputError(source_where + ": from_view and to_view have the same centre");
      }
      const Eigen::Vector3d across_raw = d0.cross(flight);
      if (across_raw.norm() < 1e-6 * flight.norm()) {
        throw InputError(source_where +
                         ": the flight segment is parallel to from_view's optical axis");
      }
      const Eigen::Vector3d across = across_raw.normalized();
      const double f = spec.focal_px > 0 ? spec.focal_px : from->camera.intrinsics.fy;
      const int w = spec.width, h = spec.height;
      fragment.width = w;
      fragment.height = h;
      const double half = (h - 1) / 2.0;
      const bool pushbroom = spec.kind == FragmentKind::kPushbroom;
      const double distance = spec.second_slit_distance;
      const Eigen::Vector3d q = (c0 + c1) / 2 + distance * d0;
      world_ray = [=](const Eigen::Vector2d& p) {
        glc::Ray ray;
        ray.origin = c0 + p.x() / (w - 1) * flight;
        if (pushbroom) {
          ray.direction = d0 + (p.y() - half) / f * across;
        } else {
          const Eigen::Vector3d p2 = q + (p.y() - half) / f * std::abs(distance) * across;
          ray.direction = (distance > 0 ? 1.0 : -1.0) * (p2 - ray.origin);
        }
        return ray;
      };
      const std::array<Eigen::Vector2d, 3> pixels = {
          Eigen::Vector2d(0, 0), Eigen::Vector2d(w - 1, 0), Eigen::Vector2d(0, h - 1)};
      for (int g = 0; g < 3; ++g) {
        const glc::Ray ray = world_ray(pixels[g]);
        fragment.generators[g] = {pixels[g], ray.origin, ray.direction};
      }
      break;
    }
    case FragmentKind::kCamera:
      fragment.camera = spec.camera;  // view_index stays -1: no source image to copy
      fragment.width = spec.camera.width;
      fragment.height = spec.camera.height;
      break;
    case FragmentKind::kGlc:
      fragment.generators = spec.generators;
      fragment.width = spec.width;
      fragment.height = spec.height;
      break;
  }

  const double x1 = fragment.width - 0.5, y1 = fragment.height - 0.5;
  if (spec.crop.empty()) {
    fragment.crop = {{-0.5, -0.5}, {x1, -0.5}, {x1, y1}, {-0.5, y1}};
  } else {
    for (size_t i = 0; i < spec.crop.size(); ++i) {
      const Eigen::Vector2d& p = spec.crop[i];
      if (p.x() < -0.5 - 1e-9 || p.y() < -0.5 - 1e-9 || p.x() > x1 + 1e-9 || p.y() > y1 + 1e-9) {
        throw InputError(where + ".crop[" + std::to_string(i) + "]: point (" +
                         std::to_string(p.x()) + ", " + std::to_string(p.y()) +
                         ") outside the fragment [-0.5, " + std::to_string(x1) + "] x [-0.5, " +
                         std::to_string(y1) + "]");
      }
    }
    fragment.crop = spec.crop;
  }
  if (world_ray) {
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (const auto& p : fragment.crop) {
      fragment.representative.push_back(world_ray(p));
      centroid += p;
    }
    fragment.representative.push_back(world_ray(centroid / double(fragment.crop.size())));
    for (auto& ray : fragment.representative) ray.direction.normalize();
  }
  return fragment;
}

std::vector<glc::Ray> RepresentativeRays(const Fragment& fragment) {
  std::vector<Eigen::Vector2d> pixels = fragment.crop;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : fragment.crop) centroid += p;
  pixels.push_back(centroid / static_cast<double>(fragment.crop.size()));
  if (!fragment.representative.empty()) return fragment.representative;
  std::vector<glc::Ray> rays;
  if (IsCameraKind(fragment.kind)) {
    for (const auto& p : pixels) {
      if (auto ray = calib::TryPixelToRay(fragment.camera, p)) rays.push_back(*ray);
    }
  } else {
    for (const auto& g : fragment.generators) rays.push_back({g.origin, g.direction.normalized()});
  }
  return rays;
}

FragmentRays::FragmentRays(const Fragment& fragment, const glc::TwoPlaneFrame& frame,
                           std::string where)
    : fragment_(&fragment), frame_(frame), glc_map_(Eigen::Matrix<double, 4, 3>::Zero()) {
  if (IsCameraKind(fragment.kind)) return;
  // stuv(p) = sum_i bary_i(p) G_i: with P = [p_i; 1] (3x3), bary = P^-1 (x, y, 1).
  Eigen::Matrix3d pixels;
  Eigen::Matrix<double, 4, 3> rays;
  for (int i = 0; i < 3; ++i) {
    const GlcGenerator& g = fragment.generators[i];
    pixels.col(i) << g.pixel.x(), g.pixel.y(), 1.0;
    const auto stuv = glc::TryToTwoPlane(frame, {g.origin, g.direction});
    if (!stuv) {
      throw InputError(where + ": generator " + std::to_string(i) +
                       " is (nearly) parallel to the mosaic's two-plane frame (angle to the "
                       "normal close to 90 degrees); give an explicit \"frame\" in the layout");
    }
    rays.col(i) = *stuv;
  }
  glc_map_ = rays * pixels.inverse();
}

std::optional<Eigen::Vector4d> FragmentRays::At(const Eigen::Vector2d& p) const {
  if (IsCameraKind(fragment_->kind)) {
    const auto ray = calib::TryPixelToRay(fragment_->camera, p);
    if (!ray) return std::nullopt;
    return glc::TryToTwoPlane(frame_, *ray);
  }
  return glc_map_ * Eigen::Vector3d(p.x(), p.y(), 1.0);
}

}  // namespace rayspace::mosaic

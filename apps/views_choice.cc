#include "apps/views_choice.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <span>
#include <sstream>

#include "glc/ray.h"

namespace rayspace::apps {
namespace {

// The probe rays of `mesh` (see the file comment of views_choice.h).
std::vector<glc::Ray> ProbeRays(const mosaic::RayMesh& mesh, bool use_copy_path) {
  std::vector<int> looked_up;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    if (!mesh.vertices[tri[0]].covered || !mesh.vertices[tri[1]].covered ||
        !mesh.vertices[tri[2]].covered) {
      continue;
    }
    if (use_copy_path && mosaic::CopyFragment(mesh, static_cast<int>(t)) >= 0) continue;
    looked_up.push_back(static_cast<int>(t));
  }
  constexpr size_t kPerTriangle = 4;
  const size_t wanted = kMaxProbeRays / kPerTriangle;
  const double stride =
      looked_up.size() > wanted ? static_cast<double>(looked_up.size()) / wanted : 1.0;
  const std::array<Eigen::Vector3d, kPerTriangle> points = {
      Eigen::Vector3d(1, 1, 1) / 3, Eigen::Vector3d(4, 1, 1) / 6, Eigen::Vector3d(1, 4, 1) / 6,
      Eigen::Vector3d(1, 1, 4) / 6};
  std::vector<glc::Ray> rays;
  for (double position = 0; position < static_cast<double>(looked_up.size()); position += stride) {
    const int t = looked_up[static_cast<size_t>(position)];
    const int frame = mosaic::TriangleFrameIndex(mesh, t);
    const Eigen::Matrix<double, 4, 3> vertex_rays = mosaic::TriangleVertexRays(mesh, t, frame);
    for (const Eigen::Vector3d& barycentric : points) {
      rays.push_back(glc::FromTwoPlane(mosaic::FrameAt(mesh, frame), vertex_rays * barycentric));
    }
  }
  return rays;
}

}  // namespace

ViewsChoice ChooseViewsPerRay(const mosaic::RayMesh& mesh, bool use_copy_path,
                              lightfield::LightField* field) {
  ViewsChoice choice;
  const std::vector<glc::Ray> rays = ProbeRays(mesh, use_copy_path);
  if (rays.empty()) {
    choice.views = 1;
    choice.reason = "auto: 1 view per ray (no triangle is looked up in the light field)";
    field->SetViews(1);
    return choice;
  }
  auto blend = [&](int k) {
    field->SetViews(k);
    std::vector<scene::RaySample> out(rays.size());
    // In chunks on all cores (each ray's answer is its own: the same samples).
    constexpr size_t kChunk = 256;
    tbb::parallel_for(size_t{0}, (rays.size() + kChunk - 1) / kChunk, [&](size_t chunk) {
      const size_t begin = chunk * kChunk, count = std::min(kChunk, rays.size() - begin);
      field->Sample(std::span(rays).subspan(begin, count), std::span(out).subspan(begin, count));
    });
    return out;
  };
  std::vector<scene::RaySample> current = blend(1);
  std::ostringstream reason;
  reason.precision(2);
  for (int k = 1; k < kMaxAutoViews; ++k) {
    std::vector<scene::RaySample> next = blend(k + 1);
    double sum = 0;
    size_t answered = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      if (current[i].alpha == 0 || next[i].alpha == 0) continue;
      sum += (current[i].rgb - next[i].rgb).cast<double>().squaredNorm();
      ++answered;
    }
    const double rms = answered > 0 ? std::sqrt(sum / (3.0 * answered)) : 0.0;
    choice.rms_to_next.push_back(rms);
    choice.probe_rays = answered;
    if (rms <= kViewsTolerance) {
      choice.views = k;
      reason << "auto: " << k << (k == 1 ? " view" : " views") << " per ray (a view more changes "
             << answered << " probe rays by " << 255 * rms << " 8-bit levels RMS, at most "
             << 255 * kViewsTolerance << ")";
      choice.reason = reason.str();
      field->SetViews(k);
      return choice;
    }
    current = std::move(next);
  }
  choice.views = kMaxAutoViews;
  reason << "auto: " << kMaxAutoViews << " views per ray, the most it considers (a view more "
         << "still changed the probe rays by " << 255 * choice.rms_to_next.back()
         << " 8-bit levels RMS at " << kMaxAutoViews - 1 << ")";
  choice.reason = reason.str();
  field->SetViews(kMaxAutoViews);
  return choice;
}

nlohmann::json ToJson(const ViewsChoice& choice) {
  return {{"chosen", choice.views},
          {"reason", choice.reason},
          {"rms_to_next", choice.rms_to_next},
          {"probe_rays", choice.probe_rays},
          {"tolerance", kViewsTolerance}};
}

}  // namespace rayspace::apps

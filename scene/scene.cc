// Embree 3 ray tracing of triangle meshes (scene.h).
#include "scene/scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "base/error.h"

namespace rayspace::scene {
namespace {

// Rays per rtcIntersect1M call: large enough for Embree's stream reordering
// into packets, small enough for the stack.
constexpr unsigned kStreamChunk = 64;

void ValidateDescription(const SceneDescription& d) {
  RAYSPACE_CHECK(!d.materials.empty(), "scene '" << d.name << "' has no materials");
  for (size_t i = 0; i < d.materials.size(); ++i) {
    const Material& m = d.materials[i];
    RAYSPACE_CHECK(std::isfinite(m.period) && m.period > 0, "material " << i << " period");
    RAYSPACE_CHECK(m.pattern != Pattern::kImage ||
                       (m.image && !m.image->empty() && m.image->type() == CV_32FC3),
                   "material " << i << " needs a CV_32FC3 image");
  }
  for (size_t i = 0; i < d.meshes.size(); ++i) {
    const Mesh& mesh = d.meshes[i];
    RAYSPACE_CHECK(mesh.material >= 0 && mesh.material < static_cast<int>(d.materials.size()),
                   "mesh " << i << " material " << mesh.material);
    RAYSPACE_CHECK(mesh.uvs.empty() || mesh.uvs.size() == mesh.positions.size(),
                   "mesh " << i << " uv count");
    for (const auto& p : mesh.positions) RAYSPACE_CHECK(p.allFinite(), "mesh " << i);
    const int n = static_cast<int>(mesh.positions.size());
    for (const auto& t : mesh.triangles) {
      RAYSPACE_CHECK(t.minCoeff() >= 0 && t.maxCoeff() < n, "mesh " << i << " index");
    }
  }
  RAYSPACE_CHECK(d.sun_direction.allFinite() && d.sun_direction.norm() > 0);
}

[[noreturn]] void EmbreeFailed(RTCDevice device, const char* what) {
  const RTCError code = device ? rtcGetDeviceError(device) : RTC_ERROR_UNKNOWN;
  throw std::runtime_error(std::string("Embree: ") + what + " failed (error " +
                           std::to_string(static_cast<int>(code)) + ")");
}

bool ValidRay(const glc::Ray& ray) {
  return ray.origin.allFinite() && ray.direction.allFinite() && ray.direction.squaredNorm() > 0;
}

}  // namespace

struct Scene::Impl {
  SceneDescription description;
  Eigen::Vector3d sun;  // unit
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  Eigen::AlignedBox3d bounds;
  size_t triangle_count = 0;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  // Ray-plane hit of `ray` with triangle `tri` of mesh `mesh` in double precision
  // (Embree works in float; the closest triangle comes from Embree, the numbers
  // from here, so depths are exact to double rounding near the origin).
  Hit Refine(const glc::Ray& ray, unsigned mesh_id, unsigned tri_id) const {
    const Mesh& mesh = description.meshes[mesh_id];
    const Eigen::Vector3i& tri = mesh.triangles[tri_id];
    const Eigen::Vector3d p0 = mesh.positions[tri[0]].cast<double>();
    const Eigen::Vector3d e1 = mesh.positions[tri[1]].cast<double>() - p0;
    const Eigen::Vector3d e2 = mesh.positions[tri[2]].cast<double>() - p0;
    Eigen::Vector3d normal = e1.cross(e2);
    // Moller-Trumbore without rejection (Embree already accepted the hit).
    const Eigen::Vector3d pvec = ray.direction.cross(e2);
    const double det = e1.dot(pvec);
    const Eigen::Vector3d tvec = ray.origin - p0;
    const Eigen::Vector3d qvec = tvec.cross(e1);
    double b1 = 0, b2 = 0, t = 0;
    if (det != 0) {
      b1 = tvec.dot(pvec) / det;
      b2 = ray.direction.dot(qvec) / det;
      t = e2.dot(qvec) / det;
    }
    // Clamp to the triangle: a hit Embree found on an edge may fall a rounding
    // error outside it here.
    b1 = std::clamp(b1, 0.0, 1.0);
    b2 = std::clamp(b2, 0.0, 1.0 - b1);
    Hit hit;
    hit.t = t;
    hit.position = ray.origin + t * ray.direction;
    const double norm = normal.norm();
    normal = norm > 0 ? Eigen::Vector3d(normal / norm) : Eigen::Vector3d::UnitZ();
    if (normal.dot(ray.direction) > 0) normal = -normal;
    hit.normal = normal;
    if (mesh.uvs.empty()) {
      hit.uv.setZero();
    } else {
      hit.uv = (1 - b1 - b2) * mesh.uvs[tri[0]].cast<double>() +
               b1 * mesh.uvs[tri[1]].cast<double>() + b2 * mesh.uvs[tri[2]].cast<double>();
    }
    hit.mesh = static_cast<int>(mesh_id);
    hit.triangle = static_cast<int>(tri_id);
    return hit;
  }

  RaySample Shade(const Hit& hit) const {
    const Mesh& mesh = description.meshes[hit.mesh];
    const Material& material = description.materials[mesh.material];
    Eigen::Vector3f albedo = EvaluateAlbedo(material, hit.uv);
    RaySample sample;
    if (material.lit) {
      const double lambert = std::max(0.0, hit.normal.dot(sun));
      const float light =
          description.ambient + (1.0f - description.ambient) * static_cast<float>(lambert);
      albedo *= light;
    }
    sample.rgb = albedo.cwiseMax(0.0f).cwiseMin(1.0f);
    sample.alpha = 1;
    sample.depth = static_cast<float>(hit.t);
    return sample;
  }

  RaySample Miss() const {
    RaySample sample;
    sample.rgb = description.sky_rgb;
    return sample;
  }
};

namespace {
void FillRayHit(const glc::Ray& ray, RTCRayHit* rh) {
  rh->ray.org_x = static_cast<float>(ray.origin.x());
  rh->ray.org_y = static_cast<float>(ray.origin.y());
  rh->ray.org_z = static_cast<float>(ray.origin.z());
  rh->ray.dir_x = static_cast<float>(ray.direction.x());
  rh->ray.dir_y = static_cast<float>(ray.direction.y());
  rh->ray.dir_z = static_cast<float>(ray.direction.z());
  rh->ray.tnear = 0.0f;
  // Invalid rays are made inactive (tnear > tfar) and reported as misses.
  rh->ray.tfar = ValidRay(ray) ? std::numeric_limits<float>::infinity() : -1.0f;
  rh->ray.mask = 0xffffffffu;
  rh->ray.time = 0.0f;
  rh->ray.id = 0;
  rh->ray.flags = 0;
  rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh->hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}
}  // namespace

Scene::Scene(SceneDescription description) : impl_(std::make_unique<Impl>()) {
  ValidateDescription(description);
  impl_->description = std::move(description);
  impl_->sun = impl_->description.sun_direction.normalized();
  Impl& impl = *impl_;
  impl.device = rtcNewDevice(nullptr);
  if (!impl.device) EmbreeFailed(nullptr, "rtcNewDevice");
  impl.scene = rtcNewScene(impl.device);
  if (!impl.scene) EmbreeFailed(impl.device, "rtcNewScene");
  // Robust: watertight traversal, no rays slipping through shared edges.
  rtcSetSceneFlags(impl.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl.scene, RTC_BUILD_QUALITY_HIGH);
  for (size_t i = 0; i < impl.description.meshes.size(); ++i) {
    const Mesh& mesh = impl.description.meshes[i];
    for (const auto& p : mesh.positions) impl.bounds.extend(p.cast<double>());
    if (mesh.triangles.empty()) continue;
    RTCGeometry geometry = rtcNewGeometry(impl.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!geometry) EmbreeFailed(impl.device, "rtcNewGeometry");
    auto* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                3 * sizeof(float), mesh.positions.size()));
    auto* indices = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), mesh.triangles.size()));
    if (!vertices || !indices) EmbreeFailed(impl.device, "rtcSetNewGeometryBuffer");
    for (size_t v = 0; v < mesh.positions.size(); ++v) {
      for (int k = 0; k < 3; ++k) vertices[3 * v + k] = mesh.positions[v][k];
    }
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      for (int k = 0; k < 3; ++k) indices[3 * t + k] = static_cast<unsigned>(mesh.triangles[t][k]);
    }
    rtcCommitGeometry(geometry);
    rtcAttachGeometryByID(impl.scene, geometry, static_cast<unsigned>(i));
    rtcReleaseGeometry(geometry);
    impl.triangle_count += mesh.triangles.size();
  }
  rtcCommitScene(impl.scene);
  if (rtcGetDeviceError(impl.device) != RTC_ERROR_NONE) EmbreeFailed(impl.device, "rtcCommitScene");
}

Scene::~Scene() = default;

void Scene::Sample(std::span<const glc::Ray> rays, std::span<RaySample> out) const {
  RAYSPACE_CHECK(rays.size() == out.size(), rays.size() << " rays, " << out.size() << " samples");
  alignas(64) RTCRayHit stream[kStreamChunk];
  for (size_t begin = 0; begin < rays.size(); begin += kStreamChunk) {
    const unsigned count =
        static_cast<unsigned>(std::min<size_t>(kStreamChunk, rays.size() - begin));
    for (unsigned i = 0; i < count; ++i) FillRayHit(rays[begin + i], &stream[i]);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcIntersect1M(impl_->scene, &context, stream, count, sizeof(RTCRayHit));
    for (unsigned i = 0; i < count; ++i) {
      const RTCRayHit& rh = stream[i];
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
        out[begin + i] = impl_->Miss();
      } else {
        out[begin + i] = impl_->Shade(impl_->Refine(rays[begin + i], rh.hit.geomID, rh.hit.primID));
      }
    }
  }
}

std::optional<Hit> Scene::Intersect(const glc::Ray& ray) const {
  alignas(16) RTCRayHit rh;
  FillRayHit(ray, &rh);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rtcIntersect1(impl_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return impl_->Refine(ray, rh.hit.geomID, rh.hit.primID);
}

Eigen::AlignedBox3d Scene::Bounds() const { return impl_->bounds; }
const SceneDescription& Scene::description() const { return impl_->description; }
size_t Scene::TriangleCount() const { return impl_->triangle_count; }

}  // namespace rayspace::scene

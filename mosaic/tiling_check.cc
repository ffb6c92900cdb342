#include "mosaic/tiling_check.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <string>
#include <unordered_map>

#include "base/error.h"
#include "glc/adjacency.h"
#include "glc/glc.h"
#include "mosaic/ray_mesh.h"

namespace rayspace::mosaic {
namespace {


// Whether two classified triangles may share an edge (see the header on
// same-type pairs). `singular_*` = the pinhole centre / orthographic direction.
bool Compatible(const glc::TwoPlaneFrame& frame, glc::GlcType a, const Eigen::Vector3d& singular_a,
                glc::GlcType b, const Eigen::Vector3d& singular_b) {
  if (a == b && a == glc::GlcType::kPinhole) {
    const Eigen::Vector3d origin = frame.world_from_frame.translation();
    const double scale = std::max({frame.spacing, (singular_a - origin).norm(),
                                   (singular_b - origin).norm()});
    return (singular_a - singular_b).norm() <= 1e-6 * scale;
  }
  if (a == b && a == glc::GlcType::kOrthographic) {
    return singular_a.cross(singular_b).norm() <= 1e-6 && singular_a.dot(singular_b) > 0;
  }
  return glc::MayShareEdge(a, b);
}

}  // namespace

TilingReport CheckTiling(const RayMesh& mesh) {
  RAYSPACE_CHECK(mesh.positions.size() == mesh.vertices.size(),
                 mesh.positions.size() << " positions, " << mesh.vertices.size() << " vertices");
  const int vertex_count = static_cast<int>(mesh.vertices.size());
  for (const auto& tri : mesh.triangles) {
    for (int v : tri) RAYSPACE_CHECK(v >= 0 && v < vertex_count, "vertex index " << v);
  }
  TilingReport report;
  const size_t n = mesh.triangles.size();
  report.types.assign(n, std::nullopt);
  std::vector<char> covered(n, 0);
  std::vector<Eigen::Vector3d> singular(n, Eigen::Vector3d::Zero());  // centre or direction

  // 1. Classify every covered triangle: a GLC with the vertex rays as generators.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256), [&](const auto& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const auto& tri = mesh.triangles[i];
      const auto& a = mesh.vertices[tri[0]];
      const auto& b = mesh.vertices[tri[1]];
      const auto& c = mesh.vertices[tri[2]];
      if (!a.covered || !b.covered || !c.covered) continue;
      covered[i] = 1;
      glc::Glc g{mesh.frame, {a.stuv, b.stuv, c.stuv}};
      if (auto classification = glc::TryClassify(g)) {
        report.types[i] = classification->type;
        if (classification->center) singular[i] = *classification->center;
        if (classification->direction) singular[i] = *classification->direction;
      }
    }
  });
  for (size_t i = 0; i < n; ++i) {
    if (!covered[i]) {
      ++report.uncovered_triangles;
      continue;
    }
    ++report.covered_triangles;
    if (report.types[i]) {
      ++report.counts[TypeIndex(*report.types[i])];
    } else {
      report.unclassified.push_back(static_cast<int>(i));
    }
  }

  // 2. Shared edges: two triangles whose edges have the same end positions.
  auto position_key = [&](int v) {
    const Eigen::Vector2d& p = mesh.positions[v];
    return std::pair<int64_t, int64_t>(std::llround(p.x() * 1024.0), std::llround(p.y() * 1024.0));
  };
  struct EdgeKey {
    std::pair<int64_t, int64_t> a, b;
    bool operator==(const EdgeKey&) const = default;
  };
  struct EdgeHash {
    size_t operator()(const EdgeKey& k) const {
      uint64_t h = 1469598103934665603ull;
      for (int64_t x : {k.a.first, k.a.second, k.b.first, k.b.second}) {
        h = (h ^ static_cast<uint64_t>(x)) * 1099511628211ull;
      }
      return static_cast<size_t>(h);
    }
  };
  struct Owner {
    int triangle;
    int p, q;  // vertex indices, ordered like the key
  };
  std::unordered_map<EdgeKey, Owner, EdgeHash> first_owner;
  first_owner.reserve(n * 2);
  for (size_t i = 0; i < n; ++i) {
    if (!report.types[i]) continue;
    const auto& tri = mesh.triangles[i];
    for (int e = 0; e < 3; ++e) {
      int p = tri[e], q = tri[(e + 1) % 3];
      auto kp = position_key(p), kq = position_key(q);
      if (kq < kp) {
        std::swap(kp, kq);
        std::swap(p, q);
      }
      if (kp == kq) continue;  // degenerate edge
      auto [it, inserted] = first_owner.emplace(EdgeKey{kp, kq}, Owner{static_cast<int>(i), p, q});
      if (inserted) continue;
      const Owner other = it->second;
      ++report.checked_edges;
      if (mesh.vertices[other.p].stuv != mesh.vertices[p].stuv ||
          mesh.vertices[other.q].stuv != mesh.vertices[q].stuv) {
        ++report.torn_edges;
      }
      const glc::GlcType ta = *report.types[other.triangle], tb = *report.types[i];
      if (!Compatible(mesh.frame, ta, singular[other.triangle], tb, singular[i])) {
        TilingViolation violation;
        violation.triangle_a = std::min(other.triangle, static_cast<int>(i));
        violation.triangle_b = std::max(other.triangle, static_cast<int>(i));
        violation.type_a = *report.types[violation.triangle_a];
        violation.type_b = *report.types[violation.triangle_b];
        violation.pixel = 0.5 * (mesh.positions[p] + mesh.positions[q]);
        report.violations.push_back(violation);
      }
    }
  }
  std::sort(report.violations.begin(), report.violations.end(),
            [](const TilingViolation& x, const TilingViolation& y) {
              return std::pair(x.triangle_a, x.triangle_b) < std::pair(y.triangle_a, y.triangle_b);
            });
  return report;
}

}  // namespace rayspace::mosaic

#include "mosaic/tiling_check.h"

#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <unordered_map>
#include <utility>

#include "base/error.h"
#include "glc/adjacency.h"
#include "glc/glc.h"
#include "mosaic/ray_mesh.h"

namespace rayspace::mosaic {
namespace {

// The plane of an EPI triangle's rays, in frame coordinates (uv plane z = 0, st
// plane z = 1): through the centroid of the six plane crossings, normal = their
// direction of least spread.
struct RayPlane {
  Eigen::Vector3d point = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::UnitZ();
  double scale = 1;  // largest distance of a crossing from the frame origin (>= 1)
};

std::array<Eigen::Vector3d, 6> Crossings(const std::array<Eigen::Vector4d, 3>& rays) {
  std::array<Eigen::Vector3d, 6> points;
  for (int i = 0; i < 3; ++i) {
    points[2 * i] = {rays[i][2], rays[i][3], 0};
    points[2 * i + 1] = {rays[i][0], rays[i][1], 1};
  }
  return points;
}

RayPlane FitRayPlane(const std::array<Eigen::Vector4d, 3>& rays) {
  const std::array<Eigen::Vector3d, 6> points = Crossings(rays);
  RayPlane plane;
  for (const Eigen::Vector3d& p : points) {
    plane.point += p / 6.0;
    plane.scale = std::max(plane.scale, p.norm());
  }
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points)
    scatter += (p - plane.point) * (p - plane.point).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  plane.normal = solver.eigenvectors().col(0);  // smallest eigenvalue first
  return plane;
}

// Two EPI triangles are one EPI cut in two iff every crossing of each lies on the
// other's plane (1e-6 of the larger scale).
bool SameRayPlane(const RayPlane& a, const std::array<Eigen::Vector4d, 3>& rays_a,
                  const RayPlane& b, const std::array<Eigen::Vector4d, 3>& rays_b) {
  const double tolerance = 1e-6 * std::max(a.scale, b.scale);
  for (const Eigen::Vector3d& p : Crossings(rays_b)) {
    if (std::abs(a.normal.dot(p - a.point)) > tolerance) return false;
  }
  for (const Eigen::Vector3d& p : Crossings(rays_a)) {
    if (std::abs(b.normal.dot(p - b.point)) > tolerance) return false;
  }
  return true;
}

// Whether two classified triangles may share an edge (see the header on
// same-type pairs). `singular_*` = the pinhole centre / orthographic direction.
// (EPI pairs are decided by SameRayPlane before this.)
bool Compatible(const glc::TwoPlaneFrame& frame, glc::GlcType a, const Eigen::Vector3d& singular_a,
                glc::GlcType b, const Eigen::Vector3d& singular_b) {
  if (a == b && a == glc::GlcType::kPinhole) {
    const Eigen::Vector3d origin = frame.world_from_frame.translation();
    const double scale =
        std::max({frame.spacing, (singular_a - origin).norm(), (singular_b - origin).norm()});
    return (singular_a - singular_b).norm() <= 1e-6 * scale;
  }
  if (a == b && a == glc::GlcType::kOrthographic) {
    return singular_a.cross(singular_b).norm() <= 1e-6 && singular_a.dot(singular_b) > 0;
  }
  return glc::MayShareEdge(a, b);
}

// Edge p-q shared by triangles a and b of different frames: both interpolate the
// edge's midpoint ray from the same end rays, each in its own frame.
void MeasureSeam(const RayMesh& mesh, int a, int b, int p, int q, SeamReport* seams) {
  const int fa = TriangleFrameIndex(mesh, a), fb = TriangleFrameIndex(mesh, b);
  const glc::Ray ra = glc::FromTwoPlane(
      FrameAt(mesh, fa), 0.5 * (VertexRayIn(mesh, p, fa) + VertexRayIn(mesh, q, fa)));
  const glc::Ray rb = glc::FromTwoPlane(
      FrameAt(mesh, fb), 0.5 * (VertexRayIn(mesh, p, fb) + VertexRayIn(mesh, q, fb)));
  const Eigen::Vector3d da = ra.direction.normalized(), db = rb.direction.normalized();
  const double angle = std::atan2(da.cross(db).norm(), da.dot(db)) * 180.0 / std::numbers::pi;
  // Distance between the two lines (parallel: from a's origin to line b).
  const Eigen::Vector3d offset = rb.origin - ra.origin;
  const Eigen::Vector3d cross = da.cross(db);
  const double distance = cross.norm() > 1e-12 ? std::abs(offset.dot(cross)) / cross.norm()
                                               : (offset - offset.dot(db) * db).norm();
  ++seams->edges;
  seams->max_angle_deg = std::max(seams->max_angle_deg, angle);
  seams->max_line_distance = std::max(seams->max_line_distance, distance);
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
  report.margins.assign(n, std::numeric_limits<double>::infinity());
  std::vector<std::string_view> decisions(n);
  std::vector<char> covered(n, 0);
  std::vector<Eigen::Vector3d> singular(n, Eigen::Vector3d::Zero());  // centre or direction
  std::vector<RayPlane> epi_planes(n);                                // EPI triangles only
  // A triangle's vertex rays in frame `frame` (default its own).
  auto rays_of = [&](size_t i, int frame = -1) {
    const Eigen::Matrix<double, 4, 3> rays = TriangleVertexRays(mesh, static_cast<int>(i), frame);
    return std::array<Eigen::Vector4d, 3>{rays.col(0), rays.col(1), rays.col(2)};
  };

  // 1. Classify every covered triangle: a GLC with the vertex rays as generators.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256), [&](const auto& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const auto& tri = mesh.triangles[i];
      const auto& a = mesh.vertices[tri[0]];
      const auto& b = mesh.vertices[tri[1]];
      const auto& c = mesh.vertices[tri[2]];
      if (!a.covered || !b.covered || !c.covered) continue;
      covered[i] = 1;
      const std::array<Eigen::Vector4d, 3> rays = rays_of(i);
      glc::Glc g{TriangleFrame(mesh, static_cast<int>(i)), rays};
      if (auto classification = glc::TryClassify(g)) {
        report.types[i] = classification->type;
        if (classification->type == glc::GlcType::kEpi) epi_planes[i] = FitRayPlane(rays);
        if (classification->center) singular[i] = *classification->center;
        if (classification->direction) singular[i] = *classification->direction;
        const glc::TypeMargin margin = glc::ClassificationMargin(*classification);
        report.margins[i] = margin.margin;
        decisions[i] = margin.decision;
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
      // Compared in one frame: triangle i's (the other triangle's may differ at a seam).
      const int frame = TriangleFrameIndex(mesh, static_cast<int>(i));
      const int other_frame = TriangleFrameIndex(mesh, other.triangle);
      if (VertexRayIn(mesh, other.p, frame) != VertexRayIn(mesh, p, frame) ||
          VertexRayIn(mesh, other.q, frame) != VertexRayIn(mesh, q, frame)) {
        ++report.torn_edges;
      }
      if (frame != other_frame)
        MeasureSeam(mesh, other.triangle, static_cast<int>(i), p, q, &report.seams);
      const glc::GlcType ta = *report.types[other.triangle], tb = *report.types[i];
      const bool compatible =
          ta == glc::GlcType::kEpi && tb == glc::GlcType::kEpi
              ? SameRayPlane(FitRayPlane(rays_of(other.triangle, frame)),
                             rays_of(other.triangle, frame), epi_planes[i], rays_of(i))
              : Compatible(FrameAt(mesh, frame), ta, singular[other.triangle], tb, singular[i]);
      if (!compatible) {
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

  // 3. Margins: the smallest per type and the triangles nearest a type boundary.
  auto entry = [&](int i) {
    TriangleMargin m;
    m.triangle = i;
    m.type = *report.types[i];
    m.margin = report.margins[i];
    m.decision = decisions[i];
    const auto& tri = mesh.triangles[i];
    m.pixel = (mesh.positions[tri[0]] + mesh.positions[tri[1]] + mesh.positions[tri[2]]) / 3.0;
    return m;
  };
  std::vector<int> classified;
  for (size_t i = 0; i < n; ++i) {
    if (!report.types[i]) continue;
    classified.push_back(static_cast<int>(i));
    std::optional<TriangleMargin>& best = report.min_margin[TypeIndex(*report.types[i])];
    if (!best || report.margins[i] < best->margin) best = entry(static_cast<int>(i));
  }
  const size_t listed = std::min(kNearestBoundaryCount, classified.size());
  auto by_margin = [&](int a, int b) {
    return std::pair(report.margins[a], a) < std::pair(report.margins[b], b);
  };
  std::partial_sort(classified.begin(), classified.begin() + listed, classified.end(), by_margin);
  for (size_t k = 0; k < listed; ++k) report.nearest_boundary.push_back(entry(classified[k]));
  return report;
}

}  // namespace rayspace::mosaic

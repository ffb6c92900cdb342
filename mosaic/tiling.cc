#include "mosaic/tiling.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <string>
#include <unordered_map>

#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "glc/adjacency.h"
#include "glc/glc.h"
#include "mosaic/mesh.h"

namespace rayspace::mosaic {
namespace {

int TypeIndex(glc::GlcType type) { return static_cast<int>(type); }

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

nlohmann::json TilingReportToJson(const TilingReport& report, size_t max_listed) {
  nlohmann::json per_type = nlohmann::json::object();
  for (glc::GlcType type : glc::kAllGlcTypes) {
    per_type[std::string(glc::ToString(type))] = report.counts[TypeIndex(type)];
  }
  nlohmann::json violations = nlohmann::json::array();
  for (size_t i = 0; i < report.violations.size() && i < max_listed; ++i) {
    const TilingViolation& v = report.violations[i];
    violations.push_back({{"triangles", {v.triangle_a, v.triangle_b}},
                          {"types", {glc::ToString(v.type_a), glc::ToString(v.type_b)}},
                          {"pixel", {v.pixel.x(), v.pixel.y()}}});
  }
  return {{"triangles",
           {{"covered", report.covered_triangles},
            {"uncovered", report.uncovered_triangles},
            {"unclassified", report.unclassified.size()},
            {"per_type", per_type}}},
          {"checked_edges", report.checked_edges},
          {"torn_edges", report.torn_edges},
          {"violation_count", report.violations.size()},
          {"violations", violations}};
}

cv::Vec3b LayoutColor(glc::GlcType type) {
  switch (type) {
    case glc::GlcType::kPinhole: return {0, 0, 255};
    case glc::GlcType::kXslit: return {255, 0, 0};
    case glc::GlcType::kPushbroom: return {0, 200, 0};
    case glc::GlcType::kOrthographic: return {0, 220, 220};
    case glc::GlcType::kPencil: return {255, 150, 0};
    case glc::GlcType::kTwistedOrthographic: return {220, 0, 220};
    case glc::GlcType::kBilinear: return {240, 230, 0};
    case glc::GlcType::kEpi: return {150, 150, 150};
  }
  return {255, 255, 255};
}

cv::Mat DrawLayoutMap(const RayMesh& mesh, const TilingReport& report) {
  RAYSPACE_CHECK(report.types.size() == mesh.triangles.size(),
                 "report of " << report.types.size() << " triangles for a mesh of "
                              << mesh.triangles.size());
  RAYSPACE_CHECK(mesh.width > 0 && mesh.height > 0);
  cv::Mat map(mesh.height, mesh.width, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  // Triangles, with 4 bits of sub-pixel precision. Vertex positions are in the
  // pixel-centre convention, which is OpenCV's drawing convention as well.
  constexpr int kShift = 4;
  constexpr double kScale = 1 << kShift;
  const cv::Vec4b unclassified(255, 255, 255, 255);
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& tri = mesh.triangles[i];
    const bool covered = mesh.vertices[tri[0]].covered && mesh.vertices[tri[1]].covered &&
                         mesh.vertices[tri[2]].covered;
    if (!covered) continue;
    cv::Point points[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d& p = mesh.positions[tri[k]];
      points[k] = cv::Point(static_cast<int>(std::lround(p.x() * kScale)),
                            static_cast<int>(std::lround(p.y() * kScale)));
    }
    cv::Scalar colour(unclassified[0], unclassified[1], unclassified[2], 255);
    if (report.types[i]) {
      const cv::Vec3b c = LayoutColor(*report.types[i]);
      colour = cv::Scalar(c[0], c[1], c[2], 255);
    }
    cv::fillConvexPoly(map, points, 3, colour, cv::LINE_8, kShift);
  }
  // Violations: white rings at the shared edges.
  const int radius = std::max(3, std::min(mesh.width, mesh.height) / 100);
  for (const TilingViolation& v : report.violations) {
    cv::circle(map, cv::Point(static_cast<int>(std::lround(v.pixel.x())),
                              static_cast<int>(std::lround(v.pixel.y()))),
               radius, cv::Scalar(255, 255, 255, 255), 1, cv::LINE_AA);
  }
  // Legend: one row per type present (and "not a GLC", "violation" if any).
  struct Row {
    cv::Scalar colour;
    std::string text;
  };
  std::vector<Row> rows;
  for (glc::GlcType type : glc::kAllGlcTypes) {
    const int64_t count = report.counts[TypeIndex(type)];
    if (count == 0) continue;
    const cv::Vec3b c = LayoutColor(type);
    rows.push_back({cv::Scalar(c[0], c[1], c[2], 255),
                    std::string(glc::ToString(type)) + " " + std::to_string(count)});
  }
  if (!report.unclassified.empty()) {
    rows.push_back({cv::Scalar(255, 255, 255, 255),
                    "not a GLC " + std::to_string(report.unclassified.size())});
  }
  if (!report.violations.empty()) {
    rows.push_back({cv::Scalar(255, 255, 255, 255),
                    "violation (ring) " + std::to_string(report.violations.size())});
  }
  if (rows.empty()) return map;
  // Scale the legend to the map (readable on 200 px to 4000 px wide maps).
  const double font = std::clamp(std::min(mesh.width, mesh.height) / 600.0, 0.3, 1.5);
  const int row_h = static_cast<int>(std::lround(22 * font));
  const int swatch = static_cast<int>(std::lround(14 * font));
  const int pad = std::max(2, row_h / 4);
  int text_w = 0;
  for (const Row& row : rows) {
    int baseline = 0;
    text_w = std::max(text_w, cv::getTextSize(row.text, cv::FONT_HERSHEY_SIMPLEX, font, 1,
                                              &baseline).width);
  }
  const int box_w = std::min(mesh.width, pad * 3 + swatch + text_w);
  const int box_h = std::min(mesh.height, pad * 2 + row_h * static_cast<int>(rows.size()));
  cv::rectangle(map, cv::Rect(0, 0, box_w, box_h), cv::Scalar(30, 30, 30, 255), cv::FILLED);
  for (size_t r = 0; r < rows.size(); ++r) {
    const int y = pad + static_cast<int>(r) * row_h;
    const int swatch_y = y + (row_h - swatch) / 2;
    cv::rectangle(map, cv::Rect(pad, swatch_y, swatch, swatch), rows[r].colour, cv::FILLED);
    cv::putText(map, rows[r].text, cv::Point(2 * pad + swatch, y + row_h - (row_h - swatch) / 2 - 1),
                cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(255, 255, 255, 255), 1, cv::LINE_AA);
  }
  return map;
}

}  // namespace rayspace::mosaic

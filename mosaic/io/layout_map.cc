#include "mosaic/io/layout_map.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "glc/glc.h"
#include "mosaic/ray_mesh.h"

namespace rayspace::mosaic {

cv::Vec3b LayoutColor(glc::GlcType type) {
  switch (type) {
    case glc::GlcType::kPinhole:
      return {0, 0, 255};
    case glc::GlcType::kXslit:
      return {255, 0, 0};
    case glc::GlcType::kPushbroom:
      return {0, 200, 0};
    case glc::GlcType::kOrthographic:
      return {0, 220, 220};
    case glc::GlcType::kPencil:
      return {255, 150, 0};
    case glc::GlcType::kTwistedOrthographic:
      return {220, 0, 220};
    case glc::GlcType::kBilinear:
      return {240, 230, 0};
    case glc::GlcType::kEpi:
      return {150, 150, 150};
  }
  return {255, 255, 255};
}

cv::Vec3b MarginColor(double margin) {
  // log10(margin) from 0 (on a boundary) to kMarginMapDecades: red -> yellow -> green.
  const double t = std::isfinite(margin)
                       ? std::clamp(std::log10(std::max(margin, 1.0)) / kMarginMapDecades, 0.0, 1.0)
                       : 1.0;
  if (t < 0.5) return {255, static_cast<uchar>(std::lround(510 * t)), 0};
  return {static_cast<uchar>(std::lround(255 * (2 - 2 * t))),
          static_cast<uchar>(std::lround(255 - 55 * (2 * t - 1))), 0};
}

cv::Mat DrawLayoutMap(const RayMesh& mesh, const TilingReport& report, LayoutMapColours colours) {
  RAYSPACE_CHECK(
      report.types.size() == mesh.triangles.size(),
      "report of " << report.types.size() << " triangles for a mesh of " << mesh.triangles.size());
  RAYSPACE_CHECK(mesh.width > 0 && mesh.height > 0);
  RAYSPACE_CHECK(
      colours != LayoutMapColours::kMargin || report.margins.size() == report.types.size(),
      "margin map of a report without margins");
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
      const cv::Vec3b c = colours == LayoutMapColours::kMargin ? MarginColor(report.margins[i])
                                                               : LayoutColor(*report.types[i]);
      colour = cv::Scalar(c[0], c[1], c[2], 255);
    }
    cv::fillConvexPoly(map, points, 3, colour, cv::LINE_8, kShift);
  }
  // Violations: white rings at the shared edges.
  const int radius = std::max(3, std::min(mesh.width, mesh.height) / 100);
  for (const TilingViolation& v : report.violations) {
    cv::circle(map,
               cv::Point(static_cast<int>(std::lround(v.pixel.x())),
                         static_cast<int>(std::lround(v.pixel.y()))),
               radius, cv::Scalar(255, 255, 255, 255), 1, cv::LINE_AA);
  }
  // Legend: one row per type present (and "not a GLC", "violation" if any).
  struct Row {
    cv::Scalar colour;
    std::string text;
  };
  std::vector<Row> rows;
  if (colours == LayoutMapColours::kMargin) {
    for (int decade : {0, kMarginMapDecades / 2, kMarginMapDecades}) {
      const cv::Vec3b c = MarginColor(std::pow(10.0, decade));
      rows.push_back({cv::Scalar(c[0], c[1], c[2], 255),
                      (decade == 0 ? "margin 1 (boundary)"
                                   : (decade == kMarginMapDecades ? "margin >= 1e" : "margin 1e") +
                                         std::to_string(decade))});
    }
  } else {
    for (glc::GlcType type : glc::kAllGlcTypes) {
      const int64_t count = report.counts[TypeIndex(type)];
      if (count == 0) continue;
      const cv::Vec3b c = LayoutColor(type);
      rows.push_back({cv::Scalar(c[0], c[1], c[2], 255),
                      std::string(glc::ToString(type)) + " " + std::to_string(count)});
    }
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
    text_w = std::max(
        text_w, cv::getTextSize(row.text, cv::FONT_HERSHEY_SIMPLEX, font, 1, &baseline).width);
  }
  const int box_w = std::min(mesh.width, pad * 3 + swatch + text_w);
  const int box_h = std::min(mesh.height, pad * 2 + row_h * static_cast<int>(rows.size()));
  cv::rectangle(map, cv::Rect(0, 0, box_w, box_h), cv::Scalar(30, 30, 30, 255), cv::FILLED);
  for (size_t r = 0; r < rows.size(); ++r) {
    const int y = pad + static_cast<int>(r) * row_h;
    const int swatch_y = y + (row_h - swatch) / 2;
    cv::rectangle(map, cv::Rect(pad, swatch_y, swatch, swatch), rows[r].colour, cv::FILLED);
    cv::putText(map, rows[r].text,
                cv::Point(2 * pad + swatch, y + row_h - (row_h - swatch) / 2 - 1),
                cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(255, 255, 255, 255), 1, cv::LINE_AA);
  }
  return map;
}

}  // namespace rayspace::mosaic

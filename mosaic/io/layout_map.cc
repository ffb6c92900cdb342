#include "mosaic/io/layout_map.h"

#include <algorithm>
#include <array>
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

namespace {

// Vertex positions with 4 bits of sub-pixel precision. They are in the
// pixel-centre convention, which is OpenCV's drawing convention as well.
constexpr int kShift = 4;

bool Covered(const RayMesh& mesh, size_t triangle) {
  const auto& tri = mesh.triangles[triangle];
  return mesh.vertices[tri[0]].covered && mesh.vertices[tri[1]].covered &&
         mesh.vertices[tri[2]].covered;
}

std::array<cv::Point, 3> TrianglePoints(const RayMesh& mesh, size_t triangle) {
  constexpr double kScale = 1 << kShift;
  std::array<cv::Point, 3> points;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d& p = mesh.positions[mesh.triangles[triangle][k]];
    points[k] = cv::Point(static_cast<int>(std::lround(p.x() * kScale)),
                          static_cast<int>(std::lround(p.y() * kScale)));
  }
  return points;
}

// The colour of triangle i on a map (white where it is not a GLC).
cv::Vec3b TriangleColour(const TilingReport& report, size_t i, LayoutMapColours colours) {
  if (!report.types[i]) return {255, 255, 255};
  return colours == LayoutMapColours::kMargin ? MarginColor(report.margins[i])
                                              : LayoutColor(*report.types[i]);
}

void CheckMapInputs(const RayMesh& mesh, const TilingReport& report, LayoutMapColours colours) {
  RAYSPACE_CHECK(
      report.types.size() == mesh.triangles.size(),
      "report of " << report.types.size() << " triangles for a mesh of " << mesh.triangles.size());
  RAYSPACE_CHECK(mesh.width > 0 && mesh.height > 0);
  RAYSPACE_CHECK(
      colours != LayoutMapColours::kMargin || report.margins.size() == report.types.size(),
      "margin map of a report without margins");
}

// Violations: rings at the shared edges (white on the map, black on the overlay).
void DrawViolations(const RayMesh& mesh, const TilingReport& report, const cv::Scalar& colour,
                    cv::Mat& image) {
  const int radius = std::max(3, std::min(mesh.width, mesh.height) / 100);
  for (const TilingViolation& v : report.violations) {
    cv::circle(image,
               cv::Point(static_cast<int>(std::lround(v.pixel.x())),
                         static_cast<int>(std::lround(v.pixel.y()))),
               radius, colour, 1, cv::LINE_AA);
  }
}

// Legend: one row per type present (and "not a GLC", "violation" if any), in
// the top-left corner on an opaque dark background; RGBA or RGB images.
void DrawLegend(const RayMesh& mesh, const TilingReport& report, LayoutMapColours colours,
                cv::Mat& image) {
  const bool rgba = image.channels() == 4;
  auto scalar = [rgba](int r, int g, int b) {
    return rgba ? cv::Scalar(r, g, b, 255) : cv::Scalar(r, g, b);
  };
  struct Row {
    cv::Scalar colour;
    std::string text;
  };
  std::vector<Row> rows;
  if (colours == LayoutMapColours::kMargin) {
    for (int decade : {0, kMarginMapDecades / 2, kMarginMapDecades}) {
      const cv::Vec3b c = MarginColor(std::pow(10.0, decade));
      rows.push_back({scalar(c[0], c[1], c[2]),
                      (decade == 0 ? "margin 1 (boundary)"
                                   : (decade == kMarginMapDecades ? "margin >= 1e" : "margin 1e") +
                                         std::to_string(decade))});
    }
  } else {
    for (glc::GlcType type : glc::kAllGlcTypes) {
      const int64_t count = report.counts[TypeIndex(type)];
      if (count == 0) continue;
      const cv::Vec3b c = LayoutColor(type);
      rows.push_back({scalar(c[0], c[1], c[2]),
                      std::string(glc::ToString(type)) + " " + std::to_string(count)});
    }
  }
  if (!report.unclassified.empty()) {
    rows.push_back(
        {scalar(255, 255, 255), "not a GLC " + std::to_string(report.unclassified.size())});
  }
  if (!report.violations.empty()) {
    rows.push_back(
        {scalar(255, 255, 255), "violation (ring) " + std::to_string(report.violations.size())});
  }
  if (rows.empty()) return;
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
  cv::rectangle(image, cv::Rect(0, 0, box_w, box_h), scalar(30, 30, 30), cv::FILLED);
  for (size_t r = 0; r < rows.size(); ++r) {
    const int y = pad + static_cast<int>(r) * row_h;
    const int swatch_y = y + (row_h - swatch) / 2;
    cv::rectangle(image, cv::Rect(pad, swatch_y, swatch, swatch), rows[r].colour, cv::FILLED);
    cv::putText(image, rows[r].text,
                cv::Point(2 * pad + swatch, y + row_h - (row_h - swatch) / 2 - 1),
                cv::FONT_HERSHEY_SIMPLEX, font, scalar(255, 255, 255), 1, cv::LINE_AA);
  }
}

}  // namespace

cv::Mat DrawLayoutMap(const RayMesh& mesh, const TilingReport& report, LayoutMapColours colours) {
  CheckMapInputs(mesh, report, colours);
  cv::Mat map(mesh.height, mesh.width, CV_8UC4, cv::Scalar(0, 0, 0, 0));
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (!Covered(mesh, i)) continue;
    const std::array<cv::Point, 3> points = TrianglePoints(mesh, i);
    const cv::Vec3b c = TriangleColour(report, i, colours);
    cv::fillConvexPoly(map, points.data(), 3, cv::Scalar(c[0], c[1], c[2], 255), cv::LINE_8,
                       kShift);
  }
  DrawViolations(mesh, report, cv::Scalar(255, 255, 255, 255), map);
  DrawLegend(mesh, report, colours, map);
  return map;
}

cv::Mat DrawLayoutOverlay(const RayMesh& mesh, const TilingReport& report, const cv::Mat& rendered,
                          LayoutMapColours colours) {
  CheckMapInputs(mesh, report, colours);
  RAYSPACE_CHECK(
      rendered.type() == CV_8UC3 && rendered.cols == mesh.width && rendered.rows == mesh.height,
      "overlay of a " << rendered.cols << "x" << rendered.rows << " image on a " << mesh.width
                      << "x" << mesh.height << " mesh");
  // The picture faded: its luminance, halfway to white.
  cv::Mat grey, faded;
  cv::cvtColor(rendered, grey, cv::COLOR_RGB2GRAY);
  grey.convertTo(grey, CV_8U, 0.5, 127.5);
  cv::cvtColor(grey, faded, cv::COLOR_GRAY2RGB);
  // Tints: every covered triangle filled with its colour, mixed in at 30 %.
  cv::Mat tint = faded.clone();
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (!Covered(mesh, i)) continue;
    const std::array<cv::Point, 3> points = TrianglePoints(mesh, i);
    const cv::Vec3b c = TriangleColour(report, i, colours);
    cv::fillConvexPoly(tint, points.data(), 3, cv::Scalar(c[0], c[1], c[2]), cv::LINE_8, kShift);
  }
  cv::Mat overlay;
  cv::addWeighted(faded, 0.7, tint, 0.3, 0.0, overlay);
  // Edges: each triangle outlined in its colour, darkened so that it shows on
  // the light background.
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    if (!Covered(mesh, i)) continue;
    const std::array<cv::Point, 3> points = TrianglePoints(mesh, i);
    const cv::Vec3b c = TriangleColour(report, i, colours);
    const cv::Point* polygon = points.data();
    const int count = 3;
    cv::polylines(overlay, &polygon, &count, 1, true,
                  cv::Scalar(0.75 * c[0], 0.75 * c[1], 0.75 * c[2]), 1, cv::LINE_AA, kShift);
  }
  DrawViolations(mesh, report, cv::Scalar(0, 0, 0), overlay);
  DrawLegend(mesh, report, colours, overlay);
  return overlay;
}

}  // namespace rayspace::mosaic

#include "mosaic/io/tiling_report_json.h"

#include <cmath>
#include <string>

#include "glc/glc.h"

namespace rayspace::mosaic {

namespace {

nlohmann::json MarginJson(const TriangleMargin& m) {
  nlohmann::json margin = nullptr;  // infinite: every decision exact
  if (std::isfinite(m.margin)) margin = m.margin;
  return {{"triangle", m.triangle},
          {"type", glc::ToString(m.type)},
          {"margin", margin},
          {"decision", std::string(m.decision)},
          {"pixel", {m.pixel.x(), m.pixel.y()}}};
}

}  // namespace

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
  nlohmann::json out = {{"triangles",
                         {{"covered", report.covered_triangles},
                          {"uncovered", report.uncovered_triangles},
                          {"unclassified", report.unclassified.size()},
                          {"per_type", per_type}}},
                        {"checked_edges", report.checked_edges},
                        {"torn_edges", report.torn_edges},
                        {"violation_count", report.violations.size()},
                        {"violations", violations},
                        {"margins", MarginsToJson(report)}};
  if (report.seams.edges > 0) {
    out["seams"] = {{"edges", report.seams.edges},
                    {"max_angle_deg", report.seams.max_angle_deg},
                    {"max_line_distance", report.seams.max_line_distance}};
  }
  return out;
}

nlohmann::json MarginsToJson(const TilingReport& report) {
  nlohmann::json per_type = nlohmann::json::object();
  for (glc::GlcType type : glc::kAllGlcTypes) {
    const std::optional<TriangleMargin>& m = report.min_margin[TypeIndex(type)];
    if (m) per_type[std::string(glc::ToString(type))] = MarginJson(*m);
  }
  nlohmann::json nearest = nlohmann::json::array();
  for (const TriangleMargin& m : report.nearest_boundary) nearest.push_back(MarginJson(m));
  return {{"min_per_type", per_type}, {"nearest_boundary", nearest}};
}

}  // namespace rayspace::mosaic

#include "mosaic/io/tiling_report_json.h"

#include <string>

#include "glc/glc.h"

namespace rayspace::mosaic {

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

}  // namespace rayspace::mosaic

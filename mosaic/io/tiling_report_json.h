// The tiling check's report as JSON (render reports, `rayspace render` summary).
#pragma once

#include <cstddef>

#include <nlohmann/json.hpp>

#include "mosaic/tiling_check.h"

namespace rayspace::mosaic {

// JSON summary: {"triangles": {"covered", "uncovered", "per_type": {name: n}},
// "checked_edges", "violation_count", "violations": [{"triangles": [a, b],
// "types": [..], "pixel": [x, y]}] (at most `max_listed` listed),
// "margins": MarginsToJson(report)}.
nlohmann::json TilingReportToJson(const TilingReport& report, size_t max_listed = 100);

// How robust the tiling's types are: {"min_per_type": {type: M}, "nearest_boundary":
// [M, ...]} with M = {"triangle", "type", "margin", "decision", "pixel": [x, y]}:
// per type present the triangle with the smallest glc::ClassificationMargin, and
// the kNearestBoundaryCount triangles with the smallest margins overall. "margin"
// (>= 1) is how many times clearer than its threshold the closest decision was
// (1: on a type boundary; null: every decision exact); "decision" names that
// boundary (e.g. "double_root": xslit / pencil).
nlohmann::json MarginsToJson(const TilingReport& report);

}  // namespace rayspace::mosaic

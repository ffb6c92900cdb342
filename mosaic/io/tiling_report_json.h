// The tiling check's report as JSON (render reports, `rayspace render` summary).
#pragma once

#include <cstddef>

#include <nlohmann/json.hpp>

#include "mosaic/tiling_check.h"

namespace rayspace::mosaic {

// JSON summary: {"triangles": {"covered", "uncovered", "per_type": {name: n}},
// "checked_edges", "violation_count", "violations": [{"triangles": [a, b],
// "types": [..], "pixel": [x, y]}] (at most `max_listed` listed)}.
nlohmann::json TilingReportToJson(const TilingReport& report, size_t max_listed = 100);

}  // namespace rayspace::mosaic

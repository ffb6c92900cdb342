// Layout files (JSON, version 1): reading, validation and writing of mosaic::Layout.
// The format is described in mosaic/layout.h and docs/layout.md.
#pragma once

#include <filesystem>
#include <string_view>

#include <nlohmann/json.hpp>

#include "mosaic/layout.h"

namespace rayspace::mosaic {

// Reads and validates a layout file. Throws InputError "FILE: field: what" for a
// missing/unsupported version, zero or negative output size, cell_px < 1,
// supersampling outside 1..16, unknown fragment kind, crop polygon with < 3
// points, self-crossing or of zero area, non-finite numbers, singular placement,
// bad frame (zero normal, spacing <= 0), views < 1. Views are resolved later
// (ValidateLayoutAgainstSequence / MeshBuilder).
Layout LoadLayout(const std::filesystem::path& file);

// The same from parsed JSON; `where` names the source in errors, relative paths
// resolve against `base_dir`.
Layout LayoutFromJson(const nlohmann::json& json, const std::filesystem::path& base_dir,
                      std::string_view where);

// JSON with the sequence path relative to `base_dir` where it lies below it.
nlohmann::json LayoutToJson(const Layout& layout, const std::filesystem::path& base_dir);

// Validates, then writes atomically (sequence path relative to the file's folder).
void SaveLayout(const Layout& layout, const std::filesystem::path& file);

// The layout's "mesh" object: {"cell_px": c} or {"cell_px": "auto", "min_px",
// "max_px", "tolerance_px"}.
nlohmann::json MeshToJson(const Layout& layout);

}  // namespace rayspace::mosaic

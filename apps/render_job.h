// `rayspace render` as one library call: load a layout and its sequence, build
// the ray mesh, check the tiling, render from the light field (and optionally
// the ray-traced ground truth of the very same rays), write the files.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>

#include <nlohmann/json.hpp>

#include "apps/accuracy.h"
#include "apps/trade.h"
#include "mosaic/io/layout_map.h"
#include "mosaic/tiling_check.h"
#include "render/parts.h"
#include "render/tiler.h"

namespace rayspace::apps {

struct RenderJob {
  std::filesystem::path layout;                     // layout JSON
  std::filesystem::path output;                     // RGBA image (PNG/TIFF/EXR)
  std::optional<std::filesystem::path> layout_map;  // PNG: triangle types (Figure 10)
  mosaic::LayoutMapColours layout_map_colours = mosaic::LayoutMapColours::kType;  // or margins
  // PNG: the mesh (edges and tints by the same colours) over the faded render
  std::optional<std::filesystem::path> layout_overlay;
  std::optional<std::filesystem::path> ground_truth;  // ray-traced image of the same rays
  // The summary as JSON (atomically; what the CLI prints on stderr), with
  // --ground-truth also the accuracy (apps/accuracy.h).
  std::optional<std::filesystem::path> report;
  std::optional<std::filesystem::path> export_rays;  // *.exr or *.npy (docs/ray_export.md)
  std::optional<int> supersampling;                  // overrides the layout's
  // --interpolation: overrides the layout's radiance.interpolation (a sequence's
  // light field and copy path; InputError for a layout that ray traces a model).
  std::optional<scene::Interpolation> interpolation;
  // --minification: overrides the layout's radiance.minification (the same rule).
  std::optional<scene::Minification> minification;
  std::optional<io::PixelType> pixel_type;  // output and ground truth; none: by extension
  bool fail_on_violations = false;          // Table 2 violations -> InputError
  // --quality fast|best|auto: cell size, supersampling, views per ray and proxy
  // chosen from a trade table (trade.json of `rayspace trade` for this layout,
  // apps/trade.h; target_db for auto). Overrides the layout's and `supersampling`.
  std::optional<Quality> quality;
  std::optional<std::filesystem::path> trade_table;
  std::optional<double> target_db;
  // Fit sampling planes (mosaic/sampling_plane.h) to the light field's depth at the
  // vertices and render with them; the summary reports the model and the
  // distortion before and after.
  bool sampling_planes = false;
  int strip_rows = 1024;  // rows rendered and written at once
  // Render only part K of N (render/parts.h) into `output`, a float EXR part file
  // for `rayspace merge`; not with layout_map, ground_truth, export_rays or a
  // pixel type other than float.
  std::optional<render::Part> part;
  size_t cache_bytes = size_t{512} << 20;  // light field image budget
  bool quiet = false;
};

struct RenderJobResult {
  render::RenderStats panorama;
  std::optional<render::RenderStats> ground_truth;
  std::optional<AccuracyReport> accuracy;  // with ground_truth
  mosaic::TilingReport tiling;
  nlohmann::json summary;  // counts, stats and stage timings (seconds)
};

// The ground truth is ray traced with the supersampling the sources were
// rendered with (sequence metadata "supersampling", as `rayspace synth` writes),
// so that it is filtered like them; without it, with the render's. Accuracy needs
// both images whole: with --ground-truth they are held in memory (48 bytes per
// output pixel) while the files are written strip by strip.
//
// Everything that can be checked is checked before the first file is written:
// output formats, the layout (InputError naming the layout file and field), the
// sequence, the light field options, and for --ground-truth the sequence's
// metadata (scene name + seed, as written by `rayspace synth`). Violations of
// Table 2 are reported (and with fail_on_violations are an InputError).
RenderJobResult RunRenderJob(const RenderJob& job);

}  // namespace rayspace::apps

// The embedded default, `rayspace demo`: a multiperspective panorama of a
// virtual flight over the built-in city (paper sec. 6.1, Figure 10), rendered
// from a light field of the flight's views and compared with the ray-traced
// ground truth of the very same rays.
//
// Steps (each timed in the report):
//  1. synth: nadir views along a straight flight over the city (calib
//     GenerateFlightPath, image right = direction of travel), colour
//     (supersampled) + float depth maps + views.json, written to
//     DIR/sequence (scene::WriteSyntheticSequence).
//  2. layout: `key_views` views evenly spaced along the flight become pinhole
//     fragments, each cropped to the central `crop_fraction` of its width and
//     placed by an integer translation so that the ground (z = 0) lines up with
//     the first key view. Neighbouring crops overlap; Algorithm 1 blends their
//     rays there, which makes the transition GLCs (mostly cross-slits, the red
//     bands of Figure 10) between the pinhole (blue) regions.
//  3. mesh + tiling check: MeshBuilder, CheckTiling (Table 2), DrawLayoutMap.
//  4. render: the tiler with the LightField (per-view depth maps as proxy, k
//     views per ray) as radiance source and as the copy path for pinhole
//     regions (a warp of the key view); again with a single plane z = 0 as proxy
//     for comparison; and the ground truth: the same mesh ray traced in the
//     scene (no copy path: every pixel's exact ray) with the sources'
//     supersampling, so that both sides are filtered alike.
//  With DemoDepth::kEstimated, between 1 and 2: the depth maps are withheld and
//     estimated from the images and cameras by `rayspace depth`'s code
//     (depth::RunDepthJob) into DIR/estimated_depth (views.json with depth and
//     confidence); the panorama and layout.json use that sequence (depth maps
//     with the plane z = 0 where they have no depth), and a third render with
//     the ray-traced depth maps is kept for comparison.
//  5. report: PSNR over covered pixels (all, pinhole regions, transition
//     regions; depth maps and plane), the pinhole regions' largest difference
//     from their source view, triangles per GLC type, Table 2 violations,
//     timings, sizes.
//
// Output (DIR, default out/demo): panorama.png (RGBA 8-bit), panorama_plane.png,
// ground_truth.png, layout_map.png, layout.json (re-renderable with `rayspace
// render DIR/layout.json -o ...`), rays.exr (float, channels origin.x .. direction.z
// per pixel, docs/ray_export.md), report.json, sequence/ (views.json, images/,
// depth/); with kEstimated also panorama_ray_traced_depth.png and
// estimated_depth/ (views.json, depth/, confidence/, report.json). Nothing is written to DIR before
// everything has been computed: the sequence is synthesised into a sibling staging folder
// "DIR.partial-<pid>" (removed on failure) and moved into DIR at the end; the other files are
// written atomically. Files of earlier runs with the same names are replaced;
// other files in DIR are left alone.
#pragma once

#include <cstdint>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "depth/estimate.h"

namespace rayspace::apps {

// Where the light field's depth maps come from.
enum class DemoDepth {
  kRayTraced,  // the depth maps ray traced with the views (exact)
  kEstimated,  // withheld: estimated from the images (depth/estimate.h), as for a real sequence
};

struct DemoOptions {
  std::filesystem::path output = "out/demo";
  uint64_t seed = 1;  // city
  // Source views.
  int image_width = 640;
  int image_height = 480;
  double horizontal_fov_deg = 60;
  double altitude = 80;        // metres above the ground
  double flight_from_x = -75;  // flight along +x over y = 0
  double flight_to_x = 75;
  double frame_spacing = 5;  // metres between views (about, see below)
  // Round the spacing so that the ground (z = 0) moves by a whole number of
  // pixels between views; the flight then ends at the last whole frame.
  bool snap_spacing_to_pixels = true;
  int source_supersampling = 2;  // per axis
  // Panorama.
  int key_views = 4;            // >= 2 pinhole fragments
  double crop_fraction = 0.75;  // of each key view's width kept, (0, 1]
  int cell_px = 16;             // mesh cell
  int views_per_ray = 2;        // light field k
  int truth_supersampling = 2;  // ground truth per axis (match the sources)
  DemoDepth depth = DemoDepth::kRayTraced;
  depth::DepthOptions depth_options;  // kEstimated: the knobs of `rayspace depth`
  bool quiet = false;
};

struct DemoResult {
  nlohmann::json report;  // what report.json holds
};

// Runs the demo (see the file comment). Throws InputError for bad options
// (naming the option) or an unusable output (DIR exists and is not a writable
// directory, or cannot be created): nothing is written then.
DemoResult RunDemo(const DemoOptions& options);

}  // namespace rayspace::apps

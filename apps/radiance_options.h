// The light field a layout asks for: its "radiance" section resolved against the
// sequence (shared by render, animate, trade and the layout generators), and what
// the report says about it (paper sec. 5.2: "When a light field is used, we can
// estimate the depth of the scene in terms of disparities").
//  - proxy "plane": the proxy plane. "depth_maps": every view's depth map
//    (InputError if a view has none). "auto": the cheapest that suffices — depth
//    maps when every view has one, unless the scene they show is flat: within
//    kFlatSceneTolerance of the proxy plane (calib::PlaneFlatness), where the
//    plane gives the same rays; else the plane (the reason says how many views
//    lack a depth map and that `rayspace depth` estimates them).
//  - Depth maps estimated from the images (the views carry confidence maps, as
//    `rayspace depth` writes them) are incomplete where stereo failed: there the
//    plane answers (LightFieldOptions::plane_fallback). Exact depth maps (from
//    `rayspace synth`) have no plane fallback: a ray no depth map answers meets no
//    surface and sees the views' background at infinity (light_field.h, step 4).
//  - plane: the layout's (radiance.plane or plane_z), else the sequence's dominant
//    surface (calib::EstimateDominantPlane: depth maps, else the cameras). The
//    resolved plane is written back into the layout so that the mesh frame's
//    spacing and the light field agree.
//  - warnings: with the plane proxy, views that look along the plane
//    (calib::LookingAlongWarning).
//  - views per ray: the layout's, or for "views": "auto" chosen by ResolveViews
//    once the mesh is built (apps/views_choice.h; until then the default 2).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/views_choice.h"
#include "calib/sequence.h"
#include "lightfield/light_field.h"
#include "mosaic/layout.h"
#include "mosaic/ray_mesh.h"

namespace rayspace::apps {

// The flatness (calib::PlaneFlatness: 99th percentile of the distance to the
// plane over the median depth) below which "auto" takes the plane over depth
// maps. 0.2 % of the depth moves a point seen by views a disparity D apart by
// 0.002 D pixels: 0.2 px at D = 100 px.
inline constexpr double kFlatSceneTolerance = 0.002;

struct ResolvedRadiance {
  lightfield::LightFieldOptions options;
  bool estimated_depth = false;       // the depth maps carry confidence maps
  std::string reason;                 // why this proxy, one sentence
  nlohmann::json plane;               // {"point", "normal", "source", "note"}
  std::vector<std::string> warnings;  // one sentence each
  std::optional<ViewsChoice> views;   // "views": "auto", once ResolveViews chose
  // The light field's ray counts after ResolveViews' probes, which RadianceReport
  // leaves out.
  lightfield::LightFieldStats probe_counts;
};

// Throws InputError naming layout->where for "depth_maps" without depth maps.
ResolvedRadiance ResolveRadiance(mosaic::Layout* layout, const calib::Sequence& sequence,
                                 size_t cache_bytes);

// "views": "auto" in the layout: k chosen on `mesh` with `field` (built from
// radiance->options; ChooseViewsPerRay, use_copy_path as the render will) and set in
// both. Otherwise nothing.
void ResolveViews(const mosaic::Layout& layout, const mosaic::RayMesh& mesh, bool use_copy_path,
                  lightfield::LightField* field, ResolvedRadiance* radiance);

// {"used": "depth_maps"|"plane", "reason", "estimated_depth", "plane",
//  "plane_fallback_rays", "infinity_rays", "unseen_rays", "filled_depth_pixels"
//  (unknown pixels of estimated maps filled as they were decoded), "views" (ToJson of the
//  views choice; only for "views": "auto")} after a render (the warnings go to the
// summary's top-level "warnings").
nlohmann::json RadianceReport(const ResolvedRadiance& radiance,
                              const lightfield::LightFieldStats& stats);

}  // namespace rayspace::apps

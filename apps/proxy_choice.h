// Which depth proxy a render uses, and why (paper sec. 5.2: "When a light field
// is used, we can estimate the depth of the scene in terms of disparities").
//
// The layout's radiance.proxy:
//  - "plane": the proxy plane.
//  - "depth_maps": every view's depth map (InputError if a view has none).
//  - "auto": depth maps when every view has one, else the plane (the report
//    says how many views lack one and that `rayspace depth` estimates them).
// Depth maps that were estimated from the images (the sequence carries a
// confidence map per view, as `rayspace depth` writes) are incomplete where
// stereo failed: there the plane answers (LightFieldOptions::plane_fallback).
// Exact depth maps (from `rayspace synth`) have no fallback: a ray that no depth
// map answers sees nothing.
#pragma once

#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "calib/sequence.h"
#include "lightfield/light_field.h"
#include "mosaic/layout.h"

namespace rayspace::apps {

struct ProxyChoice {
  lightfield::LightFieldOptions options;
  bool estimated_depth = false;  // the depth maps carry confidence maps
  std::string reason;            // one sentence for the report
};

// `where` names the layout in errors ("layouts/a.json").
ProxyChoice ChooseProxy(const mosaic::RadianceSpec& radiance, const calib::Sequence& sequence,
                        const std::string& where, const std::string& sequence_name,
                        size_t cache_bytes);

// {"used": "depth_maps"|"plane", "reason": ..., "estimated_depth": bool,
//  "plane_fallback_rays": n, "unseen_rays": n} after a render.
nlohmann::json ProxyReport(const ProxyChoice& choice, const lightfield::LightFieldStats& stats);

}  // namespace rayspace::apps

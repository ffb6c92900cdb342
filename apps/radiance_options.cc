#include "apps/radiance_options.h"

#include <algorithm>
#include <optional>
#include <sstream>

#include "base/error.h"
#include "calib/dominant_plane.h"

namespace rayspace::apps {

ResolvedRadiance ResolveRadiance(mosaic::Layout* layout, const calib::Sequence& sequence,
                                 size_t cache_bytes) {
  ResolvedRadiance result;
  lightfield::LightFieldOptions& options = result.options;
  options.views = layout->radiance.views;
  options.interpolation = layout->radiance.interpolation;
  options.minification = layout->radiance.minification;
  options.consensus_views = layout->radiance.consensus_views;
  options.cache_bytes = cache_bytes;
  const auto with_depth = std::count_if(sequence.views.begin(), sequence.views.end(),
                                        [](const calib::View& v) { return v.depth.has_value(); });
  const bool all_depth = with_depth == static_cast<long>(sequence.views.size());
  result.estimated_depth =
      all_depth && std::any_of(sequence.views.begin(), sequence.views.end(),
                               [](const calib::View& v) { return v.confidence.has_value(); });
  const std::string depth_kind =
      result.estimated_depth ? "estimated depth maps (the plane answers where they have no depth)"
                             : "exact depth maps";
  switch (layout->radiance.proxy) {
    case mosaic::ProxyChoice::kAuto:
      if (all_depth) {
        // Decided below, once the plane is known: the plane if the depth maps lie on it.
        options.proxy = lightfield::DepthProxy::kDepthMaps;
        result.reason = "auto: every view has a depth map; " + depth_kind;
      } else {
        options.proxy = lightfield::DepthProxy::kPlane;
        result.reason = "auto: " + std::to_string(sequence.views.size() - with_depth) + " of " +
                        std::to_string(sequence.views.size()) +
                        " views have no depth map, so the plane is the proxy (`rayspace depth` "
                        "estimates depth maps from the images)";
      }
      break;
    case mosaic::ProxyChoice::kDepthMaps:
      if (!all_depth) {
        throw InputError(layout->where + ": radiance.proxy: depth_maps, but the sequence " +
                         layout->sequence.string() + " has views without a depth map");
      }
      options.proxy = lightfield::DepthProxy::kDepthMaps;
      result.reason = "the layout asks for depth maps; " + depth_kind;
      break;
    case mosaic::ProxyChoice::kPlane:
      options.proxy = lightfield::DepthProxy::kPlane;
      result.reason = "the layout asks for the plane";
      break;
  }
  std::string source = "layout", note = "given by the layout";
  if (!layout->radiance.plane) {
    const calib::PlaneEstimate estimate = calib::EstimateDominantPlane(sequence);
    layout->radiance.plane = estimate.plane;
    source = estimate.source;
    note = estimate.note;
  }
  options.plane = *layout->radiance.plane;
  const glc::Plane& plane = options.plane;
  // Model only what the scene requires: depth maps that lie on the plane add
  // nothing but cost.
  if (layout->radiance.proxy == mosaic::ProxyChoice::kAuto && all_depth) {
    if (const std::optional<double> flatness = calib::PlaneFlatness(sequence, plane);
        flatness && *flatness <= kFlatSceneTolerance) {
      options.proxy = lightfield::DepthProxy::kPlane;
      std::ostringstream reason;
      reason.precision(2);
      reason << "auto: the depth maps lie on the plane (99% of the sampled points within "
             << 100 * *flatness << "% of the median depth, tolerance " << 100 * kFlatSceneTolerance
             << "%), so the plane is the proxy: the same rays at a fraction of the cost "
                "(\"proxy\": \"depth_maps\" to use them anyway)";
      result.reason = reason.str();
    }
  }
  options.plane_fallback =
      options.proxy == lightfield::DepthProxy::kDepthMaps && result.estimated_depth;
  result.plane = {{"point", {plane.point.x(), plane.point.y(), plane.point.z()}},
                  {"normal", {plane.normal.x(), plane.normal.y(), plane.normal.z()}},
                  {"source", source},
                  {"note", note}};
  if (options.proxy == lightfield::DepthProxy::kPlane) {
    const std::string warning = calib::LookingAlongWarning(sequence, plane, "the proxy plane");
    if (!warning.empty()) result.warnings.push_back(warning);
  }
  return result;
}

void ResolveViews(const mosaic::Layout& layout, const mosaic::RayMesh& mesh, bool use_copy_path,
                  lightfield::LightField* field, ResolvedRadiance* radiance) {
  if (!layout.radiance.views_auto) return;
  radiance->views = ChooseViewsPerRay(mesh, use_copy_path, field);
  radiance->probe_counts = field->Stats();
  radiance->options.views = radiance->views->views;
}

nlohmann::json RadianceReport(const ResolvedRadiance& radiance,
                              const lightfield::LightFieldStats& stats) {
  const bool depth_maps = radiance.options.proxy == lightfield::DepthProxy::kDepthMaps;
  nlohmann::json report = {
      {"used", depth_maps ? "depth_maps" : "plane"},
      {"reason", radiance.reason},
      {"estimated_depth", radiance.estimated_depth},
      {"plane", radiance.plane},
      {"plane_fallback_rays", stats.plane_fallbacks - radiance.probe_counts.plane_fallbacks},
      {"infinity_rays", stats.infinity_rays - radiance.probe_counts.infinity_rays},
      {"unseen_rays", stats.unseen_rays - radiance.probe_counts.unseen_rays},
      // (Per decode of a map, the probe's included: a map is decoded once while it fits.)
      {"filled_depth_pixels", stats.filled_depth_pixels}};
  if (radiance.views) report["views"] = ToJson(*radiance.views);
  return report;
}

}  // namespace rayspace::apps

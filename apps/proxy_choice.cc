#include "apps/proxy_choice.h"

#include <algorithm>

#include "base/error.h"

namespace rayspace::apps {

ProxyChoice ChooseProxy(const mosaic::RadianceSpec& radiance, const calib::Sequence& sequence,
                        const std::string& where, const std::string& sequence_name,
                        size_t cache_bytes) {
  ProxyChoice choice;
  choice.options.views = radiance.views;
  choice.options.plane_z = radiance.plane_z;
  choice.options.cache_bytes = cache_bytes;
  const auto with_depth = std::count_if(sequence.views.begin(), sequence.views.end(),
                                        [](const calib::View& v) { return v.depth.has_value(); });
  const bool all_depth = with_depth == static_cast<long>(sequence.views.size());
  choice.estimated_depth =
      all_depth && std::any_of(sequence.views.begin(), sequence.views.end(),
                               [](const calib::View& v) { return v.confidence.has_value(); });
  const std::string depth_kind =
      choice.estimated_depth ? "estimated depth maps (the plane answers where they have no depth)"
                             : "exact depth maps";
  switch (radiance.proxy) {
    case mosaic::ProxyChoice::kAuto:
      if (all_depth) {
        choice.options.proxy = lightfield::DepthProxy::kDepthMaps;
        choice.reason = "auto: every view has a depth map; " + depth_kind;
      } else {
        choice.options.proxy = lightfield::DepthProxy::kPlane;
        choice.reason = "auto: " + std::to_string(sequence.views.size() - with_depth) + " of " +
                        std::to_string(sequence.views.size()) +
                        " views have no depth map, so the plane is the proxy (`rayspace depth` "
                        "estimates depth maps from the images)";
      }
      break;
    case mosaic::ProxyChoice::kDepthMaps:
      if (!all_depth) {
        throw InputError(where + ": radiance.proxy: depth_maps, but the sequence " +
                         sequence_name + " has views without a depth map");
      }
      choice.options.proxy = lightfield::DepthProxy::kDepthMaps;
      choice.reason = "the layout asks for depth maps; " + depth_kind;
      break;
    case mosaic::ProxyChoice::kPlane:
      choice.options.proxy = lightfield::DepthProxy::kPlane;
      choice.reason = "the layout asks for the plane";
      break;
  }
  choice.options.plane_fallback =
      choice.options.proxy == lightfield::DepthProxy::kDepthMaps && choice.estimated_depth;
  return choice;
}

nlohmann::json ProxyReport(const ProxyChoice& choice, const lightfield::LightFieldStats& stats) {
  const bool depth_maps = choice.options.proxy == lightfield::DepthProxy::kDepthMaps;
  return {{"used", depth_maps ? "depth_maps" : "plane"},
          {"reason", choice.reason},
          {"estimated_depth", choice.estimated_depth},
          {"plane_fallback_rays", stats.plane_fallbacks},
          {"unseen_rays", stats.unseen_rays}};
}

}  // namespace rayspace::apps

// RadianceSource: anything that returns radiance (colour), coverage and distance
// for world rays — a ray-traced 3D model (scene::Scene) or a light field made of
// source views (mosaic::LightField). The paper renders a multiperspective image
// "directly from either a 3D model or a light field" (Yu & McMillan 2004, sec. 1);
// this interface is that "either".
#pragma once

#include <span>

#include <Eigen/Core>

#include "glc/ray.h"

namespace rayspace::scene {

// One ray's answer.
//  rgb   : display values in [0,1] (not linear radiance; no tone mapping needed).
//  alpha : 1 = the ray hit a surface (or the source covers it), 0 = miss.
//  depth : ray parameter t of the hit, hit = origin + t * direction (so it is in
//          metres only if the direction is unit); 0 on a miss, and for a ray that
//          sees only what lies at infinity (LightField's answer from the views'
//          background: alpha 1, no finite point).
struct RaySample {
  Eigen::Vector3f rgb = Eigen::Vector3f::Zero();
  float alpha = 0;
  float depth = 0;
};

class RadianceSource {
 public:
  virtual ~RadianceSource() = default;
  // Thread-safe; called concurrently from TBB workers with batches of rays.
  // Requires rays.size() == out.size(). Output is a pure function of each ray
  // (no dependence on batch size, order or thread count).
  virtual void Sample(std::span<const glc::Ray> rays, std::span<RaySample> out) const = 0;
};

}  // namespace rayspace::scene

// ViewSampler: bilinear samples of one source view's image at pixel positions.
//
// The tiler's copy path uses it for triangles whose three vertices come from one
// reference image (paper section 4.3: such a triangle "can be directly copied from
// the image fragment"): it warps source pixels instead of resampling rays.
// mosaic::LightField implements it over a calibrated sequence.
#pragma once

#include <cstddef>
#include <span>

#include <Eigen/Core>

#include "scene/radiance.h"

namespace rayspace::render {

class ViewSampler {
 public:
  virtual ~ViewSampler() = default;
  // Thread-safe. `pixels` are in the view's pixel coordinates (centre of the
  // top-left pixel at (0,0)); outside the image gives alpha 0.
  virtual void SampleView(size_t view_index, std::span<const Eigen::Vector2d> pixels,
                          std::span<scene::RaySample> out) const = 0;
};

}  // namespace rayspace::render

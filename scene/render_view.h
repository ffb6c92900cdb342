// Pinhole (or distorted calib::Camera) renders of a RadianceSource: colour and
// z-depth images, the source views and depth maps of synthetic sequences.
#pragma once

#include <span>

#include <opencv2/core.hpp>

#include "calib/camera.h"
#include "glc/ray.h"
#include "scene/radiance.h"

namespace rayspace::scene {

struct ViewRenderOptions {
  // Samples per pixel per axis (N -> N*N samples on a regular grid at offsets
  // (i + 0.5) / N - 0.5 pixels from the pixel centre, box filter). The
  // speed/accuracy knob: 1 = point sample at the pixel centre.
  int supersampling = 1;
};

struct ViewRender {
  cv::Mat rgb;    // CV_32FC3, RGB in [0,1]; misses contribute the source's rgb (sky)
  cv::Mat depth;  // CV_32FC1, z along the optical axis (metres) of the pixel-centre ray; 0 = miss
  cv::Mat alpha;  // CV_32FC1, coverage in [0,1] (fraction of samples that hit)
};

// Renders `camera` (pixel centre of the top-left pixel at (0,0); rays from
// calib::PixelToRay, so lens distortion is honoured). Parallel over rows with
// TBB; the output bytes do not depend on the thread count. Throws InputError if
// supersampling is outside [1, 16] or the camera size is not positive.
ViewRender RenderView(const RadianceSource& source, const calib::Camera& camera,
                      const ViewRenderOptions& options);

// Samples any number of rays in parallel (TBB, fixed batches of kSampleBatch), so
// that the result is identical for every thread count.
inline constexpr size_t kSampleBatch = 256;
void SampleParallel(const RadianceSource& source, std::span<const glc::Ray> rays,
                    std::span<RaySample> out);

}  // namespace rayspace::scene

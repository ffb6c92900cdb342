// The tiler's copy path (paper sec. 4.3): a triangle whose three vertices come
// from one source-view fragment exclusively "can be directly copied from the
// image fragment": output pixel q is the view's pixel placement^-1(q), read from
// the view's pinned 8-bit image (ViewSampler::PinViewImage) with the image's
// kernel (SampleRgb8: bilinear, bicubic or Lanczos-3).
#pragma once

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "mosaic/ray_mesh.h"
#include "render/mip_pyramid.h"
#include "render/source_image.h"
#include "scene/radiance.h"

namespace rayspace::render {

// Triangles of the mesh eligible for the copy path (three covered vertices and
// a CopyFragment).
int64_t CountCopyTriangles(const mosaic::RayMesh& mesh);

// The pinned images of the fragments one tile copies from (a tile copies from
// few fragments: linear search). Unpinned by Clear or on destruction.
class PinnedFragments {
 public:
  // The image of `fragment`'s view, pinned on first use; null if the sampler
  // cannot pin it (the caller then uses SampleView).
  const PinnedViewImage* Get(const mosaic::RayMesh& mesh, const ViewSampler& sampler, int fragment);
  void Clear() { images_.clear(); }

 private:
  std::vector<std::pair<int, std::optional<PinnedViewImage>>> images_;
};

// The copy path's mip level for placement `source` (source pixel = source * (x,
// y, 1)) and samples `spacing` output pixels apart (1 / supersampling):
// MipLevelFor(the larger singular value of source's 2x2 part times spacing).
double CopyMipLevel(const Eigen::Matrix<double, 2, 3>& source, double spacing);

// A copied sample at the view's pixel (x, y): SampleRgb8 (the image's kernel) with alpha 1 inside
// [-0.5, size - 0.5], alpha 0 outside (ViewSampler::SampleView's rule); depth 0. With
// `mip` (BlendFor of the image's pyramid at the samples' level > 0), SampleMip
// instead of SampleRgb8.
inline scene::RaySample CopySample(const PinnedViewImage& image, double x, double y,
                                   const MipBlend* mip = nullptr) {
  if (!(x >= -0.5 && y >= -0.5 && x <= image.width - 0.5 && y <= image.height - 0.5)) {
    return scene::RaySample{};
  }
  scene::RaySample value;
  if (mip != nullptr) {
    value.rgb = SampleMip(image.kernel, *mip, x, y);
  } else {
    value.rgb = SampleRgb8(image.kernel, image.rgb, image.width, image.height, x, y);
  }
  value.alpha = 1;
  value.depth = 0;
  return value;
}

// Supersampling 1: output pixels x in [x_begin, x_end) of output row y copied
// from `image` with source pixel = source * (x, y, 1), written to out[0 ..
// x_end - x_begin) as associated-alpha RGBA: (SampleRgb8 with the image's kernel,
// 1) where the source pixel is inside [-0.5, size - 0.5], `outside` elsewhere.
// What CopySample and the tiler's mean over one sample give, without the
// intermediate sample: the same bits (bilinear: where all four taps are inside
// the image, BilinearRgb8's float arithmetic is done unclamped, three channels at
// once, in the same order, with SSE2, or two pixels at once where the CPU has
// AVX2 (chosen at run time; no FMA, so the same roundings); bicubic and
// Lanczos-3: SampleRgb8 per pixel). A pixel's value depends on `source`, y and
// its x alone, not on x_begin. With the image's pyramid and level > 0 (CopyMipLevel),
// SampleMip at that level per pixel (the blend chosen once per call); level <= 0
// or no pyramid: the code above, the same bits.
void CopyRow(const PinnedViewImage& image, const Eigen::Matrix<double, 2, 3>& source, double y,
             int x_begin, int x_end, const cv::Vec4f& outside, cv::Vec4f* out, double level = 0);

// Most pixels of one InteriorBilinearAt call.
constexpr int kBilinearAtMax = 32;

// CopyRow's bilinear kernel at given source pixels: for i < count <=
// kBilinearAtMax, (r, g, b, 1) of the 8-bit RGB image (width x height, rows
// packed) at (sx[i], sy[i]) into out[i] where its four taps lie inside the
// image and the kernel's wide reads do, the same bits as SampleRgb8's bilinear
// there. Returns the pixels it did not write (bit i), which the caller samples
// otherwise. sx and sy hold count rounded up to a multiple of 4 entries (the
// extra lanes are read and not used). With `clamp`, each colour as
// min(1, max(0, c)) (the light field's clamp; alpha stays 1).
uint32_t InteriorBilinearAt(const uint8_t* rgb, int width, int height, const double* sx,
                            const double* sy, int count, cv::Vec4f* out, bool clamp = false);

}  // namespace rayspace::render

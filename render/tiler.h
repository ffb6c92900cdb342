// The GLC tiler: renders a RayMesh (paper sec. 4.3 and 5.1). Every pixel's ray
// is the affine combination of its triangle's three vertex rays, formed
// incrementally (stuv(x, y) = M (x, y, 1) per triangle, stepped by M.col(0)
// along a scanline), and looked up in a RadianceSource (a light field or a ray
// traced scene). A triangle whose three vertices come from one source-view
// fragment exclusively (CopyFragment) is instead warped from that view: output
// pixel q -> source pixel placement^-1(q), sampled through ViewSampler (the copy
// path); without a ViewSampler such triangles are looked up with the view's exact
// rays calib::PixelToRay(placement^-1(q)), the very rays the copy shows.
//
// Pixels: centre of the top-left pixel at (0,0). Supersampling N: N x N samples
// at offsets (i + 0.5)/N - 0.5 from the centre, box filter. A sample is covered
// if its triangle's three vertices are covered. Output RGBA float with
// associated (premultiplied) alpha, OpenImageIO's convention (PNG writers
// de-associate on write): the mean over the N^2 samples of (alpha * rgb, alpha),
// where a covered sample gives the source's (rgb, alpha) and an uncovered one the
// uncovered policy's: (0, 0) = transparent (the default), or (colour, 1). With an
// opaque colour, a covered sample's missing alpha (1 - alpha: rays the source does
// not see, such as sky in a light field) is filled with it too, so the output is
// opaque everywhere. Where alpha = 1 this is plain colour.
//
// Parallel over 64x64 tiles (TBB); each tile makes one RadianceSource::Sample
// call, or, for a source that is also a RaySpanSource (render/ray_span.h: the
// light field), one SampleSpans call with the tile's scanline runs of ray
// triangles (the same samples). Copied pixels are read from the view's image
// pinned through ViewSampler::PinViewImage (render/copy_path.h; with
// supersampling 1 a run of one copy triangle is one affine warp written straight
// to the output), else through one ViewSampler::SampleView call per view the
// tile copies from. Where a copy triangle's samples span more than one source
// pixel (footprint: the larger singular value of its placement's inverse over the
// supersampling) and the pinned image carries mip levels, they read those
// (render/mip_pyramid.h); else the image itself. Every pixel is a pure function
// of the mesh and the sources, so the output does not depend on the thread count
// or on strip boundaries.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "io/image_io.h"
#include "mosaic/ray_mesh.h"
#include "render/source_image.h"
#include "render/strip_writer.h"
#include "scene/radiance.h"

namespace rayspace::render {

struct RenderOptions {
  int supersampling = 1;              // per axis, 1..16
  bool uncovered_transparent = true;  // else uncovered_rgb, alpha 1
  Eigen::Vector3f uncovered_rgb = Eigen::Vector3f::Zero();
  bool use_copy_path = true;     // false: every triangle by interpolated rays
  bool export_rays = false;      // fill RenderResult::rays
  bool export_coverage = false;  // fill RenderResult::coverage
  // Sampling-plane weights w_i per mesh vertex (mosaic/sampling_plane.h; empty =
  // uniform in (s,t,u,v)): a pixel with barycentric coordinates a_i in its
  // triangle takes sum a_i w_i r_i / sum a_i w_i (projective in the pixel; both
  // parts are stepped incrementally). Copy triangles are unaffected.
  std::vector<double> sampling_weights;
  int tile_px = 64;       // tile edge (pixels)
  int strip_rows = 1024;  // RenderToFiles: rows rendered and written at once
  bool quiet = false;     // progress bar off
};

struct RenderStats {
  int64_t pixels = 0;
  int64_t copy_pixels = 0;       // pixels whose samples went through the copy path
  int64_t ray_pixels = 0;        // pixels looked up by ray
  int64_t uncovered_pixels = 0;  // pixels without any covered sample (outside every fragment)
  int64_t unseen_pixels = 0;     // pixels with covered samples, none of which the source sees
                                 // (a light field: no source view sees these rays)
  int64_t rays_sampled = 0;      // RadianceSource samples
  int64_t view_samples = 0;      // ViewSampler samples
  int64_t copy_triangles = 0;    // triangles of the mesh eligible for the copy path

  // Sums the per-sample and per-pixel counts of a part of the same render
  // (copy_triangles is a property of the mesh: kept, not summed).
  RenderStats& operator+=(const RenderStats& part) {
    pixels += part.pixels;
    copy_pixels += part.copy_pixels;
    ray_pixels += part.ray_pixels;
    uncovered_pixels += part.uncovered_pixels;
    unseen_pixels += part.unseen_pixels;
    rays_sampled += part.rays_sampled;
    view_samples += part.view_samples;
    return *this;
  }
};

struct RenderResult {
  cv::Mat rgba;      // CV_32FC4, mesh.height x mesh.width
  cv::Mat rays;      // CV_32FC(6) if export_rays: origin xyz, unit direction xyz of the
                     // pixel-centre ray (copy path: the view's exact ray; else the
                     // interpolated 2PP ray, origin on the uv plane); zeros where uncovered
  cv::Mat coverage;  // CV_32FC2 if export_coverage: per pixel, the fraction of its samples
                     // in covered triangles, and the source's alpha summed over its samples
                     // divided by their count (the fraction the source sees), whatever the
                     // uncovered policy (apps/accuracy.h tells holes apart with it)
  RenderStats stats;
};

// Renders rows [row_begin, row_end) of the mesh's output (RenderResult images of
// row_end - row_begin rows). `sampler` may be null (no copy path). Throws
// InputError for supersampling outside 1..16.
RenderResult RenderRows(const mosaic::RayMesh& mesh, const scene::RadianceSource& source,
                        const ViewSampler* sampler, const RenderOptions& options, int row_begin,
                        int row_end);

// The whole image.
RenderResult Render(const mosaic::RayMesh& mesh, const scene::RadianceSource& source,
                    const ViewSampler* sampler, const RenderOptions& options);

// Channel names of the ray export, in RenderResult::rays order (docs/ray_export.md).
inline const std::vector<std::string> kRayChannelNames = {
    "origin.x", "origin.y", "origin.z", "direction.x", "direction.y", "direction.z"};

struct RenderFiles {
  std::filesystem::path image;                             // PNG / TIFF / EXR / ... (RGBA)
  std::optional<io::PixelType> image_type = std::nullopt;  // none: io::DefaultPixelTypeFor(image)
  // The rays of RenderResult::rays: a float EXR with channels kRayChannelNames, or
  // (extension .npy) a NumPy float32 array H x W x 6 in that channel order.
  std::optional<std::filesystem::path> rays = std::nullopt;
  // Called with every strip (rows [row_begin, row_begin + strip.rgba.rows)) after it
  // is written, in row order: e.g. to measure accuracy without reading files back.
  std::function<void(int row_begin, const RenderResult& strip)> on_strip = nullptr;
  // Only these rows, as a band of the full image (a part file, render/parts.h):
  // an EXR whose data window places them; not with rays.
  std::optional<Band> band = std::nullopt;
};

// Throws InputError for an unsupported format / pixel type combination or a
// band that is not an EXR (RenderToFiles checks this before rendering).
void CheckRenderFiles(const RenderFiles& files);

// Renders strip by strip (options.strip_rows rows at a time) and writes each strip
// with OpenImageIO's write_scanlines into temporary files that are renamed over
// the destinations at the end, so memory stays bounded by a strip and nothing is
// left behind on failure. The files equal io::WriteImage of Render()'s result
// (of its band's rows, with files.band). Throws InputError as CheckRenderFiles,
// before rendering.
RenderStats RenderToFiles(const mosaic::RayMesh& mesh, const scene::RadianceSource& source,
                          const ViewSampler* sampler, const RenderOptions& options,
                          const RenderFiles& files);

}  // namespace rayspace::render

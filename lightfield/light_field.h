// LightField: radiance of arbitrary world rays resampled from a calibrated
// sequence of source views (unstructured lumigraph rendering, Buehler et al.
// 2001, as the paper's "querying a light field", sec. 4.2 and 5.1).
//
// The steps below live in lightfield/ by concept (light_field_impl.h lists them):
// light_field.cc holds the constructor and this interface; view_selection.cc the
// per-ray choice and weights (steps 2 to 5); footprints.h the candidate grid (step
// 1); depth_intersection.h a ray against a view's depth map (steps 2 and 4);
// plane_spans.cc and depth_spans.cc SampleSpans' shortcuts for the plane and the
// depth-map proxy; image_cache.h the image memory.
//
// For a wanted ray r (origin o, direction d):
//  1. Candidate views, cheaply: the ray's point P0 on the proxy plane is
//     looked up in a 2D bucket grid of the views' footprints on that plane
//     (views whose footprint is unbounded — oblique views seeing the horizon —
//     are always candidates; rays that miss the plane test every view).
//  2. The scene point on the depth proxy:
//     - kPlane: P = the ray's intersection with the plane (for every view).
//     - kDepthMaps: for each of the best candidate views (by angle at P0; the
//       best k + 2, and farther ones, up to 16, while fewer than k + 1 have a
//       valid hit), the first intersection of r with that view's depth surface:
//       the part of r in front of the camera and within the view's depth range
//       is projected into the view (an epipolar segment) and marched at
//       <= 1 pixel steps, comparing the ray's z along the optical axis with the
//       view's depth (bilinear within continuous 2x2 cells, nearest across
//       depth discontinuities); the first crossing is refined by bisection. A
//       crossing of a discontinuity "curtain" (the ray's z matches neither
//       side) is not a surface the view sees: the ray passes into space hidden
//       from the view, and marching continues to the next crossing after the
//       ray comes out in front of the surface again. The ray's surface is the nearest valid hit;
//       views whose hit is farther (by more than 1% of their distance) see past something the ray
//       meets and are dropped (occlusion handled by each view's own depth).
//       Speed: the first view (in pre-rank order) with a valid hit marches the
//       whole depth range; the others only t in [0.95, 1.05] t_first (the
//       best view sees along nearly the same ray, so a surface nearer than its
//       hit would have been its hit). Along SampleSpans' mesh triangles
//       (depth_spans.cc) the hits come instead from planes through the
//       vertices' hits, where each blended view's depth taps are shown to lie
//       on them (one view over the ray's whole march: its first surface);
//       the rest are marched as here.
//       Estimated maps (every view has a confidence map) are wrong in places,
//       and the best view's wrong hit would decide the ray alone. There the
//       best LightFieldOptions::consensus_views views with a hit (of the 16
//       best) each march the ray's whole range; a hit's support is the number
//       of those hits within consensus_tolerance of its view's distance from
//       it; the hit with the most support (ties: the earlier view) gives the
//       surface, and the views whose hits agree with it are the ones weighed.
//       SampleSpans takes this per ray (no triangle plans).
//  3. Weights (ULR): theta_i = angle between d and the view's ray to P
//     (P - C_i); the k smallest are kept, w_i = (1 - theta_i / theta_thr) /
//     max(theta_i, 1e-6) with theta_thr the (k+1)-th smallest angle (or
//     1.5 theta_k + 1e-4 if there is none), normalised to sum 1. The colour is
//     sum w_i * kernel(image_i, project_i(P)) (LightFieldOptions::interpolation:
//     bilinear by default, bicubic or Lanczos-3). k = 1 gives the single best
//     view (weight 1). With depth maps the per-view P_i is used for projection.
//  4. kDepthMaps, a ray that meets no surface in any view's depth map: with
//     plane_fallback, the plane proxy's answer (step 2, kPlane). If that finds
//     nothing too (or the fallback is off), the ray sees what lies at infinity
//     in its direction: in view v the pixel K R_v d (camera-frame z > 0, inside
//     the image), a valid sample of the view only if its depth map says "no
//     surface" there (0 over the bilinear footprint and one pixel around it) —
//     the view itself saw background there. Only exact depth maps take part: a
//     view with a confidence map (estimated depth, `rayspace depth`) writes 0
//     for "unknown", not for "nothing" (calib/sequence.h). Views rank by the
//     distance of their centre from the ray's line (the limit of the ULR angle
//     at a reference point far along the ray, see RankAtInfinity), the first
//     k + 1 valid of the 16 nearest are weighed as in step 3 with that distance
//     over the sequence's spread as the angle; depth (t) 0.
//  5. No view sees the ray (no candidate projects P inside its image, every
//     depth intersection is invalid and no view saw background at infinity):
//     alpha 0, rgb 0, depth 0. Otherwise alpha 1 and depth = t of P (hit =
//     o + t d; 0 for a ray answered at infinity).
//
// Image memory. Each source image is decoded whole, once per residency, by its
// own OpenImageIO ImageInput (io::ReadImage; no OpenImageIO ImageCache is shared
// between threads or outlives a LightField), copied into rayspace's own buffers
// — 8-bit RGB colour and float depth, one block per view — and held in an LRU of
// at most `cache_bytes` (a block in use by a running Sample call is pinned, so
// memory may exceed the budget by the blocks one batch needs at once: the colour
// blocks of the views it blends and, with depth maps, the depth blocks of the
// views it intersects or checks at infinity (step 4), at most k + 16 per ray of
// a coherent batch, which shares most of them; a decode's staging
// Mat is freed as soon as it is copied). With minification, a colour block's mip
// levels (at most a third of its bytes) are built once, when a sample first needs
// them, and are not counted in the budget. Untiled JPEG/PNG sources cannot be read
// partially without decoding from the top, so a tile cache would thrash; whole
// blocks are resampled in a tight loop (no per-sample TextureSystem lookups).
// Rays of one batch that are coherent (the tiler sends tiles) touch the same few
// views, so a budget of a few images suffices for a flight sequence of any length.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "calib/sequence.h"
#include "glc/plane.h"
#include "glc/ray.h"
#include "render/ray_span.h"
#include "render/source_image.h"
#include "scene/radiance.h"

namespace rayspace::lightfield {

enum class DepthProxy {
  kPlane,      // LightFieldOptions::plane (world, any orientation)
  kDepthMaps,  // each view's depth map (every view must have one)
};

struct LightFieldOptions {
  int views = 2;  // k >= 1: views blended per ray
  DepthProxy proxy = DepthProxy::kPlane;
  glc::Plane plane = glc::PlaneAtZ(0);  // kPlane (and candidate pre-selection)
  // kDepthMaps: a ray that no view's depth map answers (unknown pixels of
  // estimated, incomplete depth maps) is intersected with the plane instead of
  // coming out transparent. Off for exact depth maps: there, no answer means
  // the ray meets no surface, and the views' background at infinity answers it
  // (step 4 of the file comment; whatever the option, only from views without a
  // confidence map, and only where the plane found nothing).
  bool plane_fallback = false;
  // kDepthMaps: the unknown pixels of each estimated map (a view with a
  // confidence map) are filled when it is decoded, between the known depths
  // around them (ImageCache, depth/fill.h), so a ray meets a surface there
  // instead of marching through the hole to whatever lies behind it; the files
  // are not changed. Holes open to the image border or to a surface's outside
  // stay unknown (plane_fallback answers there).
  bool fill_depth_holes = true;
  // kDepthMaps with estimated maps only (every view has a confidence map): the
  // ray's surface is the hit that most of the best `consensus_views` views with a
  // hit agree on, within `consensus_tolerance` of the view's distance (step 2 of
  // the file comment); 0 views: the nearest hit, as for exact maps. At most 16.
  int consensus_views = 6;
  double consensus_tolerance = 0.06;
  size_t cache_bytes = size_t{512} << 20;  // LRU budget for decoded images (> 0)
  // How each view's image is read at a projected position (render::SampleRgb8), for
  // Sample, SampleSpans, SampleView and the pinned images of the copy path alike.
  scene::Interpolation interpolation = scene::Interpolation::kBilinear;
  // Where a sample's footprint in a view spans more than one of its pixels, kMip
  // reads the view's mip levels (render/mip_pyramid.h): the pinned images of the
  // copy path, and SampleSpans over a triangle whose views its vertices agree on
  // (plane proxy; docs/lightfield.md, "Minification"). Sample, SampleView and the
  // other spans read level 0 whatever this says (they know no footprint).
  scene::Minification minification = scene::Minification::kMip;
};

struct LightFieldStats {
  size_t resident_bytes = 0;        // decoded blocks held now
  size_t peak_resident_bytes = 0;   // maximum ever held
  int64_t loads = 0;                // blocks decoded (misses)
  int64_t hits = 0;                 // block requests served from the LRU
  int64_t plane_fallbacks = 0;      // kDepthMaps rays answered by the plane (plane_fallback)
  int64_t infinity_rays = 0;        // kDepthMaps rays that meet no surface, answered at infinity
  int64_t unseen_rays = 0;          // rays that no view sees (alpha 0)
  int64_t filled_depth_pixels = 0;  // unknown pixels of estimated maps filled (fill_depth_holes)
};

class LightField : public scene::RadianceSource,
                   public render::RaySpanSource,
                   public render::ViewSampler {
 public:
  // Validates the sequence (at least one view; with kDepthMaps every view has a
  // depth map) and the options (views >= 1, cache_bytes > 0, finite plane with a
  // non-zero normal):
  // InputError naming the option or "views[i].depth". Reads image headers only
  // (sizes are checked against the cameras: InputError naming the file); pixels
  // (and each depth map's depth range) are decoded lazily, on first use.
  LightField(const calib::Sequence& sequence, const LightFieldOptions& options);
  ~LightField() override;
  LightField(const LightField&) = delete;
  LightField& operator=(const LightField&) = delete;

  // See the file comment. Thread-safe; deterministic per ray.
  void Sample(std::span<const glc::Ray> rays, std::span<scene::RaySample> out) const override;

  // Sample of each span's rays, the same samples (render::RaySpanSource). With
  // the plane proxy a run whose two end rays provably bound the views of every
  // ray in between (see plane_spans.cc) projects only those views. With depth
  // maps a mesh triangle's samples take their hits from the planes through its
  // vertices' hits where each view's depth map is shown to hold them, and the
  // vertices' interpolated weights (depth_spans.cc; docs/lightfield.md states
  // the tolerance); the other samples are Sample's.
  void SampleSpans(std::span<const render::RaySpan> spans,
                   std::span<scene::RaySample> out) const override;
  // SampleSpans' answers as RGBA (render::RaySpanSource): with the plane proxy a
  // span of a planned triangle is written straight to its row.
  bool SampleSpansRgba(std::span<const render::RaySpan> spans,
                       std::span<float* const> rgba) const override;
  // Drops the selections kept at mesh-vertex rays (the depth-map proxy's vertex
  // table, lightfield/vertex_table.h; answers do not depend on it).
  void BeginRender() const override;

  // Copy path: samples (options().interpolation) of view `view_index`'s image at its pixels
  // (centre of the top-left pixel at (0,0); samples in [-0.5, size - 0.5] are
  // clamped to the border pixels, outside gives alpha 0). depth is 0.
  // RAYSPACE_CHECK on view_index out of range or size mismatch.
  void SampleView(size_t view_index, std::span<const Eigen::Vector2d> pixels,
                  std::span<scene::RaySample> out) const override;

  // The view's image, decoded if needed and pinned (see render::ViewSampler).
  // RAYSPACE_CHECK on view_index out of range.
  std::optional<render::PinnedViewImage> PinViewImage(size_t view_index) const override;

  // The k views (with weights, normalised) that Sample would blend for `ray`,
  // best first; empty if none sees it. For tests and tools.
  struct ViewWeight {
    int view = -1;
    double weight = 0;
    double angle_rad = 0;  // ULR angle (at infinity: line distance over the views' spread)
    double t = 0;          // ray parameter of the scene point; 0: the point at infinity (step 4)
    Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // where the view is sampled
  };
  std::vector<ViewWeight> SelectViews(const glc::Ray& ray) const;

  // Changes k, the views blended per ray (options().views; >= 1, else
  // RAYSPACE_CHECK), keeping the decoded images: model selection compares
  // answers for several k on one light field (apps/views_choice.h). Not while a
  // Sample or SampleSpans call runs.
  void SetViews(int views);

  size_t ViewCount() const;
  const calib::Sequence& sequence() const;
  const LightFieldOptions& options() const;
  LightFieldStats Stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rayspace::lightfield

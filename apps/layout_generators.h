// Layouts generated from a user's own sequence (`rayspace layout KIND SEQUENCE
// -o LAYOUT.json`): the layout file that `render` and `animate` take as is.
// docs/layout.md "Generated layouts" has the user reference.
//
// Common geometry. The scene's dominant surface is calib::EstimateDominantPlane
// (depth maps, else the cameras), written into the layout as radiance.plane so
// that render uses the same plane. Every view's principal ray must meet it in
// front of the view. Ground point g_i = that meeting point. The output image is
// the plane seen orthographically: output pixel (x, y) is the plane point
// O + res (x e_a + y e_b), e_a = the direction of travel on the plane (first to
// last ground point), e_b = +-(normal x e_a), the sign that keeps the first view's
// image orientation (the output is not mirrored against the views), res = metres
// per output pixel (default the first key view's ground sample distance at its
// centre, distance along the axis / fx; `height` or `ground_resolution` override).
// A fragment's placement is the affine map fitted to its pixels' rays on the
// plane (exact for views parallel to the plane); placements within 1e-5 of a
// whole-pixel translation (views parallel to the plane at the panorama's own
// resolution) are rounded to whole pixels so that key regions are copies.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <nlohmann/json.hpp>

#include "calib/sequence.h"
#include "mosaic/layout.h"
#include "mosaic/ray_mesh.h"

namespace rayspace::apps {

enum class Transition { kBlend, kPushbroom, kXslit };
// Throws InputError naming `where` for anything but blend, pushbroom, xslit.
Transition ParseTransition(const std::string& name, const std::string& where);

struct PanoramaOptions {
  // Key views: every `every_m` metres along the ground track, or every
  // `every_views` views (and the last view); neither: evenly spaced, as few as
  // keep each next key's ground point within 45% of the first view's image
  // from its centre.
  double every_m = 0;
  int every_views = 0;
  // Transition between key regions: kBlend = overlapping crops blended by
  // Algorithm 1 (cross-slit-like GLCs); kPushbroom / kXslit = explicit strip
  // fragments between neighbouring key views (the cross-slit's second slit lies
  // twice the ground distance along the first view's axis, beyond the ground),
  // blended with the key regions over a seam of 10% of the key spacing.
  Transition transition = Transition::kBlend;
  // Width of the blended transition (kBlend) or of the strip (others), as a
  // fraction of the distance between neighbouring key centres, in (0, 1).
  double transition_fraction = 0.4;
  int height = 0;                // output height (pixels); 0 = from the resolution
  double ground_resolution = 0;  // metres per output pixel; 0 = the first key's
  int cell_px = 16;
  int views_per_ray = 2;
};

struct StripOptions {
  Transition kind = Transition::kPushbroom;  // kPushbroom or kXslit
  int height = 0;
  double ground_resolution = 0;
  int cell_px = 16;
  int views_per_ray = 2;
};

struct GeneratedLayout {
  mosaic::Layout layout;   // sequence = the sequence file (absolute)
  nlohmann::json summary;  // what was chosen: plane, resolution, keys, fragments
};

// An omni-perspective image of a turntable object (paper Figure 11c): every side
// once, left to right as the object turns. The views, sorted by their azimuth
// around the turntable axis (the sequence's "turntable", else the axis the
// cameras circle), starting at `start_view`, are placed side by side as whole-pixel
// copies, view k's principal column at output column x_k, where neighbouring
// strips join at `radius` from the axis: x_{k+1} - x_k = the pixel distance in
// view k between its principal point and the point at `radius` on view k+1's
// principal ray (mean of both directions), rounded to whole mesh cells. Each view
// is cropped to its strip [x_k - pitch_{k-1}/2, x_k + pitch_k/2] widened by
// `transition_fraction` of each pitch, where Algorithm 1 blends neighbours; the
// first and last strips reach half the closing gap outwards, so the strips cover
// 360 degrees of azimuth exactly once. The layout has one two-plane frame per
// pair of neighbours (output columns x_k .. x_{k+1}; the first and last reach the
// image edges), its normal the first pair's mean optical axis, then each one the
// mirror image of the previous one across the plane of view x_k's principal
// column: the seams are exact (mosaic/ray_mesh.h "Several frames").
struct OmniOptions {
  double radius = 0;  // metres from the axis where strips join; 0 = median principal-pixel depth
  std::string start_view;  // id of the leftmost view; empty = the sequence's first
  // Overlap of neighbouring strips blended by Algorithm 1, as a fraction of their
  // pitch, [0, 1); 0: they meet, and the one cell across the join interpolates.
  double transition_fraction = 0;
  int cell_px = 2;
  int views_per_ray = 2;
};

// A collage of named regions of turntable views (paper Figures 1 and 11b): a base
// view, and regions of other views laid over it, each a rectangle of its view
// placed (whole pixels) so that the region's anchor point (the scene point its
// centre pixel sees, from the depth map, else the point nearest the turntable
// axis on that ray) lands where the base view sees it. Every region is blended
// with the base over a band of `blend_px` around its edge (the region's crop is
// grown by half of it, and the base keeps a notch shrunk by the other half).
struct NeocubistRegion {
  std::string name;         // fragment name ("region<i>" if empty)
  std::string view;         // view id
  Eigen::AlignedBox2d box;  // the region in that view's pixels
};
struct NeocubistOptions {
  std::string base_view;  // view id of the base; empty = the sequence's first view
  std::vector<NeocubistRegion> regions;
  double blend_px = 16;
  // Uncovered and unseen pixels (sky rays in a blend band that no view saw as
  // background at infinity) take the colour of the base view's top-left pixel, its
  // background; false: transparent.
  bool background_from_base = true;
  int cell_px = 8;
  int views_per_ray = 2;
};
// Parses "[NAME=]VIEW:X0,Y0,X1,Y1" (a --region value); throws InputError naming `where`.
NeocubistRegion ParseNeocubistRegion(const std::string& text, const std::string& where);

// Throws InputError naming the sequence file for too few views (< 2), a
// turntable (views looking from all around: use omni or neocubist), views that
// do not look at the dominant plane, views that do not move, neighbouring key
// views that do not overlap, and bad options (naming the option).
GeneratedLayout MakePanoramaLayout(const std::filesystem::path& sequence_file,
                                   const PanoramaOptions& options);

// One pushbroom (or cross-slit) fragment over the whole sequence, first to last
// view; the path must be straight (every camera centre within 2% of the path
// length of the line). Errors as for the panorama.
GeneratedLayout MakeStripLayout(const std::filesystem::path& sequence_file,
                                const StripOptions& options);

// The span of the view directions' azimuth around `axis` along the middle vertex
// row of a mesh (unwrapped from left to right; degrees).
double DirectionAzimuthSpanDeg(const mosaic::RayMesh& mesh, const Eigen::Vector3d& axis);

// Throws InputError naming the sequence file for too few views (< 3), a
// sequence whose views do not surround an axis (a flight), a view that does not
// see the turntable centre, neighbouring views that do not overlap (one does not
// see the other's joining point, or their strip does not fit in the view), no
// depth maps and no radius, and bad options (naming the option).
GeneratedLayout MakeOmniLayout(const std::filesystem::path& sequence_file,
                               const OmniOptions& options);

// Throws InputError for unknown views, a region outside its view, overlapping
// regions, a region whose anchor the base view does not see, fewer than one
// region, and bad options.
GeneratedLayout MakeNeocubistLayout(const std::filesystem::path& sequence_file,
                                    const NeocubistOptions& options);

}  // namespace rayspace::apps

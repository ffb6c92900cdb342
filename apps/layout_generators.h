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

#include <nlohmann/json.hpp>

#include "calib/sequence.h"
#include "mosaic/layout.h"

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

}  // namespace rayspace::apps

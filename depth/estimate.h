// The depth stage: a depth map and a confidence map for every view of a
// sequence, from its images and cameras alone (multi-view stereo).
//
// Per view, in order:
//  1. Candidate neighbours by baseline that share a frustum with the view, and
//     the frustum's depth range (neighbours.h, depth_range.h), or the user's
//     range.
//  2. A coarse plane sweep (longest image side kCoarseSide px, twice the
//     hypotheses) over that range, checked for consistency with the candidates'
//     coarse maps: sample points of the view's scene.
//  3. From those points: the final neighbours (shared field of view and
//     triangulation angle) and the depth range (the points' 2 % .. 98 % inverse
//     depth quantiles, extended over dense clusters beyond them and widened by
//     25 % of their span; depth_range.h), unless the user gave one or the
//     sequence carries sparse points (COLMAP's points3D) that the view sees:
//     then the same quantiles of those.
//  4. The plane sweep at `scale` (plane_sweep.h: ZNCC over the window, best half
//     of the neighbours, semi-global aggregation, sub-hypothesis refinement).
//  5. The consistency check against the neighbours' maps (consistency.h), the
//     small holes it leaves filled from their sides (fill.h), a median filter
//     over the known depths (median.h), then resampling onto the view's own
//     pixels (and lens distortion).
// Depth is z along the optical axis in the sequence's units, 0 = unknown, as
// `rayspace synth` writes it; confidence is the share of the view's neighbours
// that confirm the depth (half its source's for a filled pixel).
//
// Images are read from the views' paths; `view.depth` is never read. Parallel
// inside each view with TBB; the result does not depend on the thread count.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "calib/sequence.h"
#include "depth/depth_range.h"
#include "depth/neighbours.h"

namespace rayspace::depth {

inline constexpr int kCoarseSide = 160;

// The speed/accuracy knobs (docs/depth.md lists their cost and effect).
struct DepthOptions {
  int neighbours = 4;         // views matched against each view, 1..16
  int window = 7;             // ZNCC window side (px, odd, 3..31)
  int hypotheses = 128;       // depth planes of the sweep, 8..1024
  double scale = 1.0;         // sweep resolution as a fraction of the image size, (0, 1]
  double consistency = 0.01;  // relative depth agreement a neighbour must confirm, (0, 1)
  // Gaussian low-pass before matching (0 = none, up to 8): sigma in px of every
  // matching level for images at least kSmoothingWidth px wide, proportionally
  // less for narrower ones (MatchingSigma). Rendered images carry texture up to
  // the sampling limit (stripes a few px apart: crosswalks, grid roofs), which
  // bilinear sampling at the sweep's sub-pixel shifts changes more than a shift by
  // a whole stripe period does, so without the low-pass it matches better at a
  // wrong depth than at the true one. Photographs are band-limited by their lens
  // already: 0 keeps their detail.
  double smoothing = 1.5;
  std::optional<std::pair<double, double>> depth_range;  // user NEAR FAR (m)
  bool quiet = false;                                    // no progress bar
};

// The low-pass sigma used for a view `width` px wide: `smoothing` x min(1, width /
// kSmoothingWidth). A narrower rendering of a scene has already averaged its finest
// texture away (supersampling), and blurring it fully removes the detail it has
// left: measured on city flights 160, 240 and 640 px wide.
inline constexpr double kSmoothingWidth = 640;
double MatchingSigma(double smoothing, int width);

// Throws InputError naming the option ("--window: ...") for a value out of range.
void CheckDepthOptions(const DepthOptions& options);

struct ViewDepth {
  cv::Mat depth;             // CV_32FC1, the camera's size; z (m), 0 = unknown
  cv::Mat confidence;        // CV_32FC1, the camera's size, in [0, 1]; 0 where unknown
  DepthRange range;          // the range swept
  std::string range_source;  // "user", "sparse points", "coarse sweep" or "frustum"
  std::vector<Neighbour> neighbours;
  double coverage = 0;  // share of the view's pixels with a depth
};

struct DepthEstimate {
  std::vector<ViewDepth> views;  // one per sequence view, same order
  nlohmann::json Report(const calib::Sequence& sequence) const;  // per-view summary
};

// The views [begin, end) whose maps are wanted (end -1: to the last view).
struct ViewRange {
  int begin = 0;
  int end = -1;
};

// `where` names the sequence in errors. Throws InputError for fewer than 2 views,
// a view that shares no field of view with any other, bad options, or an
// unreadable image (of a view the estimate reads).
// With a `views` range (a part of the views, for several machines), only those
// views get maps (the others' ViewDepth stay empty). The other views are read and
// swept only where the wanted ones need them: their neighbours' sweeps for the
// consistency check, the coarse sweeps that choose those neighbours, and the
// images all of these match against; each with the same code and inputs as in a
// whole run, so a wanted view's maps are bit for bit those of a whole run.
DepthEstimate EstimateDepth(const calib::Sequence& sequence, const DepthOptions& options,
                            std::string_view where = "sequence", ViewRange views = {});

}  // namespace rayspace::depth

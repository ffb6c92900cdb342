// Accuracy of a rendered multiperspective image against the ray-traced truth of
// its rays: one place for PSNR, SSIM, per-region figures and hole counts (used
// by `rayspace render --ground-truth --report`, `rayspace demo` and `rayspace
// trade`).
//
// Inputs are two renders of the tiler (render/tiler.h) with
// RenderOptions::export_coverage: the image under test and the truth (usually
// the same mesh ray traced in the synthetic scene, no copy path), plus the test
// image's mesh and tiling report, which label every output pixel by the
// triangle under its centre: its GLC type (Table 1) and whether it is copied
// from a source view (CopyFragment) or looked up by ray.
//
// Pixels.
//  - outside_fragments: no sample of the pixel lies in a covered triangle (the
//    layout puts no fragment there).
//  - unseen: some samples are covered, but the radiance source sees less than
//    half of them (a light field: no source view sees these rays).
//  - compared ("covered pixels"): every sample of the test image's pixel is in a
//    covered triangle, and the truth sees the whole pixel (coverage 1, truth
//    alpha 1: no sky, no partial edge pixel). Unseen pixels among them stay in
//    the comparison (their colour is what the user gets) and are counted as
//    `unseen_compared`.
// Colours: associated RGB clamped to [0, 1].
//  - PSNR = 10 log10(1 / MSE), MSE over the three channels of the compared
//    pixels (99 dB for MSE 0, none for no pixel).
//  - SSIM (Wang et al. 2004): per channel, Gaussian window sigma 1.5 (11x11),
//    C1 = 0.01^2, C2 = 0.03^2, on images whose non-compared pixels are set to
//    the truth's value; the SSIM map averaged over the compared pixels and the
//    channels.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "mosaic/tiling_check.h"

namespace rayspace::mosaic {
struct RayMesh;
}

namespace rayspace::apps {

struct RegionAccuracy {
  int64_t pixels = 0;             // compared pixels in the region
  double mse = 0;                 // per channel, [0, 1] units
  std::optional<double> psnr_db;  // none without pixels
  std::optional<double> ssim;     // none without pixels
};

struct AccuracyReport {
  RegionAccuracy all;         // every compared pixel
  RegionAccuracy copied;      // pixel centre in a copy-path triangle
  RegionAccuracy ray_lookup;  // pixel centre in a ray-looked-up triangle (the transition bands)
  std::array<RegionAccuracy, mosaic::kGlcTypeCount> per_type;  // by the centre triangle's type
  int64_t pixels = 0;                                          // all output pixels
  int64_t outside_fragments = 0;                               // see the file comment
  int64_t unseen = 0;           // covered, the source sees less than half of the samples
  int64_t unseen_compared = 0;  // of `unseen`, pixels inside the comparison
  int64_t truth_unseen = 0;     // covered, the truth sees less than the whole pixel (sky, edges)
};

// Per-pixel labels of an output image from its mesh (see the file comment).
struct PixelLabels {
  cv::Mat type;  // CV_8S: glc::GlcType index of the centre triangle, -1 uncovered/unclassified
  cv::Mat copy;  // CV_8U: 1 if the centre triangle is copied from a source view
};
PixelLabels LabelPixels(const mosaic::RayMesh& mesh, const mosaic::TilingReport& tiling,
                        bool use_copy_path);

// `image`, `truth`: CV_32FC4 of one size; `coverage`, `truth_coverage`: their
// RenderResult::coverage (CV_32FC2). RAYSPACE_CHECK on size or type mismatch.
AccuracyReport MeasureAccuracy(const cv::Mat& image, const cv::Mat& coverage, const cv::Mat& truth,
                               const cv::Mat& truth_coverage, const PixelLabels& labels);

// The colour-only figures of `mask` (CV_8U, nonzero = compared).
RegionAccuracy CompareRegion(const cv::Mat& image, const cv::Mat& truth, const cv::Mat& mask);

nlohmann::json ToJson(const RegionAccuracy& region);
// {"psnr_db", "ssim", "pixels", "regions": {"copied", "ray_lookup", "per_type": {...}},
//  "holes": {"outside_fragments", "unseen", "unseen_compared", "truth_unseen"}}
nlohmann::json ToJson(const AccuracyReport& report);

}  // namespace rayspace::apps

// A source view prepared for matching: grey levels on an undistorted pinhole
// camera at the matching resolution, and the maps back to the view's own pixels.
//
// Matching needs straight epipolar geometry (a plane maps to a plane by a
// homography), so images with lens distortion are undistorted first
// (calib::ComputeUndistortionMaps) and the depth estimated on that pinhole image is
// resampled back onto the distorted pixel grid at the end (ToViewPixels). Depth is
// z along the optical axis, which the undistortion does not change.
#pragma once

#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "calib/camera.h"
#include "calib/sequence.h"

namespace rayspace::depth {

struct StereoView {
  calib::Camera camera;  // pinhole (no distortion), the size of `grey`
  cv::Mat grey;          // CV_32FC1, luma in [0, 1], low-passed (see PrepareStereoViews)
};

// K = [fx skew cx; 0 fy cy; 0 0 1] of `camera` (its distortion ignored).
Eigen::Matrix3d PinholeMatrix(const calib::Camera& camera);

// The pinhole camera of `camera` resampled by `factor` (> 0): width and height
// rounded, focal lengths and principal point scaled about the pixel corner
// (cx' = (cx + 0.5) sx - 0.5 with sx = width'/width), distortion dropped.
calib::Camera ResampledPinhole(const calib::Camera& camera, double factor);

// Reads `view.image` (any format OpenImageIO reads; 1 to 4 channels, RGB(A)
// order), converts it to luma, undistorts it if the camera has distortion, and
// resamples it by each factor in `factors` (area averaging when shrinking), then
// low-passes each with a Gaussian of sigma `smoothing` px of its own resolution
// (0 = none; resampling by area averaging does not remove texture near the new
// sampling limit, so every level needs it). Throws InputError naming the file if it cannot be read
// or its size is not the camera's.
std::vector<StereoView> PrepareStereoViews(const calib::View& view,
                                           const std::vector<double>& factors, double smoothing);

// Resamples a depth map estimated on `stereo` (a ResampledPinhole of `camera`)
// onto the pixels of `camera` (its size and distortion): each pixel takes the
// depth of its undistorted position in `stereo`, bilinear in inverse depth where
// the four samples agree to `agreement` (relative) and are all known, the nearest
// sample otherwise (so depth edges do not smear into values no surface has).
// Works for `confidence` maps too with agreement ignored (`is_depth` false).
cv::Mat ToViewPixels(const cv::Mat& map, const StereoView& stereo, const calib::Camera& camera,
                     bool is_depth, double agreement = 0.01);

}  // namespace rayspace::depth

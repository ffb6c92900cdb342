// Checkerboard calibration (`rayspace calib checkerboard`): OpenCV corner
// detection with sub-pixel refinement and calibrateCamera, as OpenCV's own
// calibration sample does it (samples/cpp/calibration.cpp).
//
// World of the calibrated views (z up, as everywhere in rayspace): the board lies
// on z = 0, inner corner (i, j) (i along the board's width, j along its height,
// row-major as findChessboardCorners orders them) at (i, -j, 0) * square_size,
// and the cameras are above it (z > 0). (OpenCV's board frame is this rotated by
// 180 degrees about x: (i, j, 0) with z into the board.) Units are those of
// square_size (metres by convention).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "calib/sequence.h"

namespace rayspace::calib {

struct CheckerboardOptions {
  std::vector<std::filesystem::path> images;
  int board_width = 9;   // inner corners per row
  int board_height = 6;  // inner corners per column
  double square_size = 0.025;
  // Distortion model fitted: 4 (k1 k2 p1 p2), 5 (+ k3) or 8 (rational k4 k5 k6).
  int distortion_terms = 5;
  bool fix_aspect_ratio = false;  // CALIB_FIX_ASPECT_RATIO with fx/fy = aspect_ratio
  double aspect_ratio = 1.0;
  bool zero_tangential = false;      // CALIB_ZERO_TANGENT_DIST
  bool fix_principal_point = false;  // CALIB_FIX_PRINCIPAL_POINT (image centre)
  int subpixel_window = 11;          // half size of cornerSubPix's search window [px]
  // Views whose RMS reprojection error exceeds this are rejected and the camera
  // re-calibrated without them (once). 0 = keep every view with a board.
  double max_view_rms_px = 0;
};

struct RejectedView {
  std::filesystem::path image;
  std::string reason;
};

struct CheckerboardResult {
  Camera camera;                    // intrinsics and size; pose identity
  double rms_px = 0;                // RMS reprojection error over all used corners
  Sequence sequence;                // the used views, posed in the board frame
  std::vector<double> view_rms_px;  // per used view
  std::vector<RejectedView> rejected;
};

// Throws InputError for bad options, unreadable images, or fewer than 3 views
// with a detected board (saying which were rejected and why).
CheckerboardResult CalibrateCheckerboard(const CheckerboardOptions& options);

// Expands shell patterns (*, ?, [...]) in `patterns`; plain names are kept (and
// must exist). Sorted by name, duplicates removed. Throws InputError if a pattern
// matches nothing.
std::vector<std::filesystem::path> ExpandImagePatterns(const std::vector<std::string>& patterns);

// .json: the calibrated views as a sequence file (metadata: rms, rejections);
// .yml/.yaml/.xml: OpenCV FileStorage with camera_matrix and
// distortion_coefficients as OpenCV's calibration sample writes them (plus
// image size, board, square size, flags, avg_reprojection_error,
// per_view_reprojection_errors). Atomic.
void WriteCalibration(const CheckerboardResult& result, const CheckerboardOptions& options,
                      const std::filesystem::path& output);

// Human-readable report: RMS, intrinsics, per-view errors, rejected views.
std::string CalibrationReport(const CheckerboardResult& result);

}  // namespace rayspace::calib

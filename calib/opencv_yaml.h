// OpenCV FileStorage intrinsics (YAML/XML as OpenCV's calibration samples write
// them) and pose lists -> sequence.
//
// Intrinsics file: "camera_matrix" (3x3 [fx s cx; 0 fy cy; 0 0 1]),
// "distortion_coefficients" (4, 5, 8, or 12/14 whose extra thin-prism/tilt terms
// are zero), optional "image_width"/"image_height". OpenCV's pixel convention is
// rayspace's: nothing to convert.
//
// Pose file (JSON, rayspace's choice; paths relative to it):
//   {"poses": [
//      {"image": "img/0001.png", "world_from_cam": [[...], [...], [...], [0,0,0,1]]},
//      {"image": "img/0002.png", "rvec": [rx, ry, rz], "tvec": [tx, ty, tz]},
//      ...]}
// "world_from_cam" is rayspace's 4x4 row-major pose; "rvec"/"tvec" are OpenCV's
// (Rodrigues rotation vector and translation of cam_from_world, as solvePnP and
// calibrateCamera return: X_cam = R(rvec) X_world + tvec). Optional "id" per pose.
#pragma once

#include <filesystem>
#include <optional>

#include <nlohmann/json.hpp>

#include "calib/sequence.h"

namespace rayspace::calib {

struct OpenCvIntrinsics {
  Intrinsics intrinsics;
  std::optional<int> width, height;  // image_width / image_height if present
};

// Throws InputError naming the file and the node.
OpenCvIntrinsics ReadOpenCvIntrinsics(const std::filesystem::path& file);

// Writes camera_matrix, distortion_coefficients, image_width, image_height and
// the members of `extra` (numbers, strings, arrays of numbers) as OpenCV's
// calibration sample does; the format (YAML or XML) follows the extension.
// Atomic.
void WriteOpenCvIntrinsics(const std::filesystem::path& file, const Camera& camera,
                           const nlohmann::json& extra = nlohmann::json::object());

struct OpenCvImportOptions {
  bool check_files = true;  // images must exist and match the camera size
};

// One camera (the intrinsics file) for every pose of `poses_json`.
Sequence ImportOpenCv(const std::filesystem::path& intrinsics_file,
                      const std::filesystem::path& poses_json,
                      const OpenCvImportOptions& options = {});

}  // namespace rayspace::calib

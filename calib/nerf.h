// NeRF-style transforms.json (Blender synthetic scenes, instant-ngp, nerfstudio,
// COLMAP's colmap2nerf) -> sequence.
//
// Intrinsics, top-level or per frame (a frame's value wins):
//   "w", "h"                 image size (else read from the first image's header)
//   "fl_x", "fl_y"           focal lengths [px]; or "camera_angle_x" (and
//                            "camera_angle_y"): fx = w/2 / tan(angle_x/2); fy = fx
//                            unless fl_y or camera_angle_y says otherwise
//   "cx", "cy"               principal point, default w/2, h/2; in the tools'
//                            +0.5 pixel-centre convention (they copy COLMAP's),
//                            converted by FromCornerPixelConvention
//   "k1", "k2", "p1", "p2" [, "k3"]   OpenCV radial-tangential distortion
// Poses: frames[i].transform_matrix is camera-to-world in the OpenGL camera
// convention (x right, y up, z backwards); world_from_cam = M * diag(1, -1, -1)
// turns it into rayspace's x right, y down, z forward. The world frame is kept.
// frames[i].file_path is relative to the JSON file; without an extension (the
// Blender scenes' "./train/r_0") ".png" is appended. Ids are the file paths.
#pragma once

#include <filesystem>

#include "calib/sequence.h"

namespace rayspace::calib {

struct NerfImportOptions {
  bool check_files = true;  // images must exist and match the camera size
};

// Throws InputError naming the file and the field ("transforms.json: frames[2].transform_matrix:
// ...").
Sequence ImportNerf(const std::filesystem::path& transforms_json,
                    const NerfImportOptions& options = {});

}  // namespace rayspace::calib

// COLMAP sparse models -> sequence.
//
// Reads cameras.txt + images.txt, or cameras.bin + images.bin (COLMAP's default
// output; the text files win if both exist). Camera models SIMPLE_PINHOLE,
// PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV and FULL_OPENCV map exactly onto the
// OpenCV model of calib/camera.h (COLMAP's OPENCV *is* OpenCV's k1 k2 p1 p2;
// its radial models are k1 [k2] with zero tangential terms). Other models are an
// InputError naming the camera.
//
// Conventions converted here:
//  - COLMAP's pixel centre of the top-left pixel is (0.5, 0.5), rayspace's is (0,0):
//    the principal point goes through FromCornerPixelConvention (calib/camera.h),
//    the only place that offset is applied.
//  - COLMAP stores cam_from_world (qw qx qy qz, tx ty tz: X_cam = R X_world + t);
//    rayspace stores world_from_cam = its inverse.
//  - COLMAP's world frame is arbitrary (whatever the reconstruction chose); it is
//    kept as is (not re-oriented to z up).
// Views are ordered by image name; their id is the image name. Images are looked
// up in `image_dir` (NAME is relative to it).
#pragma once

#include <cstdint>
#include <filesystem>

#include "calib/sequence.h"

namespace rayspace::calib {

// The largest binary model file read (cameras.bin, images.bin, points3D.bin;
// each is read whole). Text files: limits::kMaxTextFileBytes.
inline constexpr int64_t kMaxColmapBinaryBytes = int64_t{1} << 32;

struct ColmapImportOptions {
  // Folder the image names are relative to. Empty: the first of <model>/images,
  // <model>/../images, <model>/../../images that exists (COLMAP's usual
  // project/images + project/sparse/0 layout), else <model>.
  std::filesystem::path image_dir;
  bool check_files = true;  // images must exist and match the camera sizes
};

// Throws InputError naming the file, line (text) or record (binary) and field.
Sequence ImportColmap(const std::filesystem::path& model_dir,
                      const ColmapImportOptions& options = {});

// Writers for the same formats (tests, and handing cameras to COLMAP): a model
// with the given views, each camera as PINHOLE / OPENCV / FULL_OPENCV as its
// distortion needs, no 3D points. Images are named by their path relative to
// `image_dir`.
void WriteColmapText(const Sequence& sequence, const std::filesystem::path& image_dir,
                     const std::filesystem::path& model_dir);

}  // namespace rayspace::calib

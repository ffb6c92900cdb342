// A calibrated sequence: an ordered list of views (camera, image, optional depth
// map and mask), what kind of sequence it is, and free-form metadata.
//
// File format (JSON, version 1). Paths are relative to the file's folder (absolute
// paths are kept as they are); in memory they are absolute.
//
//   {
//     "version": 1,
//     "kind": "flight_path" | "turntable" | "unordered",
//     "turntable": {"center": [x, y, z], "axis": [x, y, z]},   // kind turntable only
//     "metadata": {...},                                       // anything, optional
//     "views": [
//       {"id": "000000",                     // optional, default: the index; unique
//        "image": "images/000000.png",
//        "depth": "depth/000000.exr",        // optional: float z along the optical axis, 0 = none
//        "confidence": "confidence/000000.exr",  // optional: float in [0, 1] per depth pixel
//        "mask": "masks/000000.png",         // optional
//        "width": 640, "height": 480,
//        "intrinsics": {"fx": 500, "fy": 500, "cx": 319.5, "cy": 239.5, "skew": 0,
//                       "distortion": [k1, k2, p1, p2, k3]},   // 0, 4, 5 or 8 numbers
//        "world_from_cam": [[r00, r01, r02, tx], [r10, ...], [...], [0, 0, 0, 1]]},
//       ...]
//   }
//
// world_from_cam is 4x4 row-major (an array of 4 rows, or 16 numbers), mapping
// camera coordinates (x right, y down, z forward) to world coordinates (z up);
// pixel centre of the top-left pixel at (0,0). See calib/camera.h.
//
// Validation on load, each error an InputError "FILE: field: what is wrong":
// unsupported version or kind, missing or non-finite fields, width/height <= 0,
// fx/fy <= 0, principal point more than one image size outside the image,
// |skew| > 10 fx, distortion size not 0/4/5/8, rotation not orthonormal
// (|R^T R - I| > 1e-6) or det(R) != +1, bottom row not (0 0 0 1), duplicate ids,
// missing image/depth/confidence/mask files, and their sizes where they disagree
// with the camera (read from the file header only). "confidence" (written by
// `rayspace depth`) is optional like "depth"; files without it read as before.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "calib/camera.h"

namespace rayspace::calib {

inline constexpr int kSequenceVersion = 1;

enum class SequenceKind { kFlightPath, kTurntable, kUnordered };
std::string_view ToString(SequenceKind kind);  // "flight_path", "turntable", "unordered"
// Throws InputError naming `where` for an unknown name.
SequenceKind ParseSequenceKind(std::string_view name, std::string_view where);

struct Turntable {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit
};

struct View {
  std::string id;
  Camera camera;
  std::filesystem::path image;  // absolute after load
  std::optional<std::filesystem::path> depth, mask;
  // How much to trust each depth pixel, [0, 1] (estimated depth; none for exact depth).
  std::optional<std::filesystem::path> confidence;
};

// The most scene points a sequence keeps (an importer keeps an even subsample).
inline constexpr size_t kMaxSparsePoints = 20000;

struct Sequence {
  SequenceKind kind = SequenceKind::kUnordered;
  std::optional<Turntable> turntable;
  std::vector<View> views;
  // Scene points from structure from motion (COLMAP's points3D), world frame, at
  // most kMaxSparsePoints: the dominant plane (calib/dominant_plane.h) and the
  // depth stage's range come from them when there are no depth maps.
  std::vector<Eigen::Vector3d> sparse_points;
  nlohmann::json metadata = nlohmann::json::object();
};

struct LoadOptions {
  // Check that image/depth/mask files exist and match the camera size. Off for
  // tools that write the images afterwards (a renderer given only cameras).
  bool check_files = true;
};

// Reads and validates `file`. Throws InputError naming the file and the field.
Sequence LoadSequence(const std::filesystem::path& file, const LoadOptions& options = {});

// The same from parsed JSON; `where` names the source in errors ("views.json"),
// relative paths are resolved against `base_dir`.
Sequence SequenceFromJson(const nlohmann::json& json, const std::filesystem::path& base_dir,
                          std::string_view where, const LoadOptions& options = {});

// JSON of `sequence` with paths relative to `base_dir` where they lie below it
// (otherwise absolute).
nlohmann::json SequenceToJson(const Sequence& sequence, const std::filesystem::path& base_dir);

// Writes `sequence` to `file` atomically (paths relative to the file's folder).
// Validates the in-memory sequence (not the files) first; throws InputError.
void SaveSequence(const Sequence& sequence, const std::filesystem::path& file);

// One camera as the fields of a view: "width", "height", "intrinsics",
// "world_from_cam" (other fields of `value` are not read), validated as on load
// (ValidateCamera); throws InputError naming `where` ("views.json: views[3]"). And
// back: those four fields.
Camera CameraFromJson(const nlohmann::json& value, const std::string& where);
nlohmann::json CameraToJson(const Camera& camera);

// Validation of one camera, shared with the importers; `where` is the field
// prefix ("views.json: views[3]"). Throws InputError.
void ValidateCamera(const Camera& camera, std::string_view where);

// A 4x4 row-major matrix from JSON (4 rows of 4 numbers, or 16 numbers), and
// its check as a rigid pose (bottom row 0 0 0 1, orthonormal rotation to 1e-6,
// det +1; the rotation is projected onto the nearest rotation). Shared with the
// importers; throw InputError naming `where`.
Eigen::Matrix4d Matrix4FromJson(const nlohmann::json& value, std::string_view where);
Eigen::Isometry3d RigidPoseFromMatrix(const Eigen::Matrix4d& matrix, std::string_view where);

// The file checks of LoadSequence for one view: image (and depth, confidence, mask if set)
// exist and their sizes match the camera; `where` is the view's field prefix.
void CheckViewFiles(const View& view, std::string_view where);

// The one id rule of the importers (COLMAP, NeRF transforms.json, OpenCV poses):
// a view's id is its image's file name without the extension ("images/000002.png"
// -> "000002", as the views `synth` and `calib path` generate are named); if two
// images of one import share that name (cam1/0001.png and cam2/0001.png), every
// id of the import is the image path as the format gives it, without the
// extension and a leading "./" ("cam1/0001"). An explicit id (OpenCV poses' "id")
// replaces the rule for its view. `names` are the paths as the format gives them;
// InputError naming `where` if two ids still repeat (a.png and a.jpg).
std::vector<std::string> ImportedViewIds(const std::vector<std::string>& names,
                                         std::string_view where);

// Views for generated cameras: ids "000000", "000001", ...; images
// "<base_dir>/images/<id>.png"; depth "<base_dir>/depth/<id>.exr" if `with_depth`.
std::vector<View> ViewsForCameras(const std::vector<Camera>& cameras,
                                  const std::filesystem::path& base_dir, bool with_depth);

}  // namespace rayspace::calib

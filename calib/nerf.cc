#include "calib/nerf.h"

#include <cmath>
#include <set>

#include "base/error.h"
#include "base/limits.h"
#include "io/image_io.h"
#include "io/json_io.h"

namespace rayspace::calib {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// A number from the frame if it has it, else from the top level.
std::optional<double> Lookup(const json& frame, const json& root, const char* key,
                             const std::string& frame_where, const std::string& top) {
  if (const json* v = io::OptionalField(frame, key, frame_where)) {
    return io::RequireFiniteNumber(*v, io::FieldName(frame_where, key));
  }
  if (const json* v = io::OptionalField(root, key, top))
    return io::RequireFiniteNumber(*v, top + key);
  return std::nullopt;
}

}  // namespace

Sequence ImportNerf(const fs::path& file, const NerfImportOptions& options) {
  const json root = io::ReadJsonFile(file);
  const std::string top = file.string() + ": ";
  if (!root.is_object())
    throw InputError(file.string() + ": expected a JSON object with \"frames\"");
  const fs::path base_dir = fs::absolute(file).parent_path();
  const json& frames = io::RequireArray(io::RequireField(root, "frames", top), top + "frames");

  Sequence sequence;
  sequence.kind = SequenceKind::kUnordered;
  std::set<std::string> ids;
  std::vector<std::string> file_paths;
  for (size_t i = 0; i < frames.size(); ++i) {
    const std::string where = io::IndexName(top + "frames", i);
    const json& frame = frames[i];
    View view;
    // Image path.
    const std::string path_text =
        io::RequireString(io::RequireField(frame, "file_path", where), where + ".file_path");
    if (path_text.empty()) throw InputError(where + ".file_path: empty");
    fs::path image(path_text);
    if (!image.has_extension()) image += ".png";
    view.image = (image.is_absolute() ? image : base_dir / image).lexically_normal();
    if (!ids.insert(path_text).second)
      throw InputError(where + ".file_path: duplicate \"" + path_text + "\"");
    file_paths.push_back(path_text);

    // Image size.
    const auto w = Lookup(frame, root, "w", where, top);
    const auto h = Lookup(frame, root, "h", where, top);
    Camera& camera = view.camera;
    if (w && h) {
      const double side = static_cast<double>(limits::kMaxImageSide);
      if (*w != std::round(*w) || *h != std::round(*h) || *w < 1 || *h < 1 || *w > side ||
          *h > side) {
        throw InputError(where + ": w, h: expected integers in 1.." +
                         std::to_string(limits::kMaxImageSide));
      }
      camera.width = static_cast<int>(*w);
      camera.height = static_cast<int>(*h);
    } else {
      std::error_code error;
      if (!fs::is_regular_file(view.image, error)) {
        throw InputError(where +
                         ": no \"w\"/\"h\" and the image is missing: " + view.image.string());
      }
      const io::ImageHeader header = io::ReadImageHeader(view.image);
      camera.width = header.width;
      camera.height = header.height;
    }

    // Focal lengths.
    Intrinsics& in = camera.intrinsics;
    const auto fl_x = Lookup(frame, root, "fl_x", where, top);
    const auto fl_y = Lookup(frame, root, "fl_y", where, top);
    const auto angle_x = Lookup(frame, root, "camera_angle_x", where, top);
    const auto angle_y = Lookup(frame, root, "camera_angle_y", where, top);
    const auto from_angle = [&](double angle, int size, const char* name) {
      if (!(angle > 0 && angle < M_PI)) {
        throw InputError(where + ": " + name + ": expected 0 < angle < pi radians, got " +
                         std::to_string(angle));
      }
      return 0.5 * size / std::tan(0.5 * angle);
    };
    if (fl_x) {
      in.fx = *fl_x;
    } else if (angle_x) {
      in.fx = from_angle(*angle_x, camera.width, "camera_angle_x");
    } else {
      throw InputError(where + ": no focal length (\"fl_x\" or \"camera_angle_x\")");
    }
    if (fl_y) {
      in.fy = *fl_y;
    } else if (angle_y) {
      in.fy = from_angle(*angle_y, camera.height, "camera_angle_y");
    } else {
      in.fy = in.fx;
    }
    // Principal point: +0.5 convention, default the image centre.
    const auto cx = Lookup(frame, root, "cx", where, top);
    const auto cy = Lookup(frame, root, "cy", where, top);
    const Eigen::Vector2d pp = FromCornerPixelConvention(
        Eigen::Vector2d(cx ? *cx : 0.5 * camera.width, cy ? *cy : 0.5 * camera.height));
    in.cx = pp.x();
    in.cy = pp.y();
    // Distortion.
    const char* keys[] = {"k1", "k2", "p1", "p2", "k3"};
    std::vector<std::optional<double>> d;
    bool any = false;
    for (const char* key : keys) {
      d.push_back(Lookup(frame, root, key, where, top));
      any = any || d.back().has_value();
    }
    if (any) {
      for (int k = 0; k < 4; ++k) in.distortion.push_back(d[k].value_or(0.0));
      if (d[4]) in.distortion.push_back(*d[4]);
    }

    // Pose: OpenGL camera-to-world -> OpenCV axes.
    const std::string pose_where = where + ".transform_matrix";
    const Eigen::Matrix4d gl =
        Matrix4FromJson(io::RequireField(frame, "transform_matrix", where), pose_where);
    const Eigen::Matrix4d cv = gl * Eigen::Vector4d(1, -1, -1, 1).asDiagonal();
    camera.world_from_cam = RigidPoseFromMatrix(cv, pose_where);
    ValidateCamera(camera, where);
    if (options.check_files) CheckViewFiles(view, where);
    sequence.views.push_back(std::move(view));
  }
  const std::vector<std::string> view_ids = ImportedViewIds(file_paths, top + "frames");
  for (size_t i = 0; i < view_ids.size(); ++i) sequence.views[i].id = view_ids[i];
  sequence.metadata["source"] = {{"format", "nerf"},
                                 {"file", fs::absolute(file).lexically_normal().string()}};
  return sequence;
}

}  // namespace rayspace::calib

#include "calib/sequence.h"

#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include <Eigen/SVD>

#include "base/error.h"
#include "base/limits.h"
#include "io/image_io.h"
#include "io/json_io.h"

namespace rayspace::calib {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// A stored rotation is accepted if R^T R is the identity to this (max entry). JSON
// keeps 17 significant digits, so our own files are exact; 1e-6 lets through
// rotations printed with ~7 digits by other tools, and nothing that is not a
// rotation. The accepted matrix is projected to the nearest rotation.
constexpr double kOrthonormalTolerance = 1e-6;
// The last row of world_from_cam must be (0 0 0 1) to this.
constexpr double kBottomRowTolerance = 1e-9;

std::string Number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

[[noreturn]] void Fail(std::string_view where, const std::string& what) {
  throw InputError(std::string(where) + ": " + what);
}

Eigen::Vector3d ReadVector3(const json& value, std::string_view where) {
  const json& array = io::RequireArray(value, where, 3);
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = io::RequireFiniteNumber(array[i], io::IndexName(where, i));
  return v;
}

json Vector3Json(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

// 4x4 row-major: 4 rows of 4 numbers, or 16 numbers.
}  // namespace

Eigen::Matrix4d Matrix4FromJson(const json& value, std::string_view where) {
  if (!value.is_array() || (value.size() != 4 && value.size() != 16)) {
    Fail(where, "expected a 4x4 row-major matrix (4 rows of 4 numbers, or 16 numbers)");
  }
  Eigen::Matrix4d m;
  if (value.size() == 16) {
    for (int i = 0; i < 16; ++i) {
      m(i / 4, i % 4) = io::RequireFiniteNumber(value[i], io::IndexName(where, i));
    }
  } else {
    for (int r = 0; r < 4; ++r) {
      const std::string row_where = io::IndexName(where, r);
      const json& row = io::RequireArray(value[r], row_where, 4);
      for (int c = 0; c < 4; ++c) {
        m(r, c) = io::RequireFiniteNumber(row[c], io::IndexName(row_where, c));
      }
    }
  }
  return m;
}

// Checks a world_from_cam matrix and returns it as a rigid transform.
// Every test is written so that NaN fails it (a NaN compares false).
Eigen::Isometry3d RigidPoseFromMatrix(const Eigen::Matrix4d& m, std::string_view where) {
  if (!m.allFinite()) Fail(where, "must be finite (got NaN or infinity)");
  if (!((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() <= kBottomRowTolerance)) {
    Fail(where, "last row must be [0, 0, 0, 1]");
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double error = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(error <= kOrthonormalTolerance)) {
    Fail(where, "rotation is not orthonormal (max |R^T R - I| = " + Number(error) + ")");
  }
  if (r.determinant() < 0) Fail(where, "rotation is a reflection (det = -1)");
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = svd.matrixU() * svd.matrixV().transpose();
  pose.translation() = m.topRightCorner<3, 1>();
  return pose;
}

namespace {

json MatrixJson(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix4d m = pose.matrix();
  json rows = json::array();
  for (int r = 0; r < 4; ++r) {
    rows.push_back(json::array({m(r, 0), m(r, 1), m(r, 2), m(r, 3)}));
  }
  return rows;
}

fs::path ResolvePath(const json& value, const fs::path& base_dir, std::string_view where) {
  const std::string text = io::RequireString(value, where);
  if (text.empty()) Fail(where, "empty path");
  const fs::path path(text);
  return (path.is_absolute() ? path : base_dir / path).lexically_normal();
}

std::string RelativeText(const fs::path& path, const fs::path& base_dir) {
  const fs::path absolute = fs::absolute(path).lexically_normal();
  const fs::path relative = absolute.lexically_relative(base_dir);
  return (relative.empty() ? absolute : relative).generic_string();
}

// Existence and size of an image the view refers to (header only).
void CheckImageFile(const fs::path& path, const Camera& camera, std::string_view where) {
  std::error_code error;
  if (!fs::is_regular_file(path, error)) Fail(where, "file not found: " + path.string());
  io::ImageHeader header;
  try {
    header = io::ReadImageHeader(path);
  } catch (const InputError& e) {
    Fail(where, e.what());
  }
  if (header.width != camera.width || header.height != camera.height) {
    Fail(where, path.filename().string() + " is " + std::to_string(header.width) + "x" +
                    std::to_string(header.height) + " but the camera is " +
                    std::to_string(camera.width) + "x" + std::to_string(camera.height));
  }
}

Intrinsics ReadIntrinsics(const json& value, std::string_view where) {
  Intrinsics in;
  in.fx = io::RequireFiniteNumber(io::RequireField(value, "fx", where), io::FieldName(where, "fx"));
  in.fy = io::RequireFiniteNumber(io::RequireField(value, "fy", where), io::FieldName(where, "fy"));
  in.cx = io::RequireFiniteNumber(io::RequireField(value, "cx", where), io::FieldName(where, "cx"));
  in.cy = io::RequireFiniteNumber(io::RequireField(value, "cy", where), io::FieldName(where, "cy"));
  if (const json* skew = io::OptionalField(value, "skew", where)) {
    in.skew = io::RequireFiniteNumber(*skew, io::FieldName(where, "skew"));
  }
  if (const json* distortion = io::OptionalField(value, "distortion", where)) {
    const std::string d_where = io::FieldName(where, "distortion");
    io::RequireArray(*distortion, d_where);
    for (size_t i = 0; i < distortion->size(); ++i) {
      in.distortion.push_back(io::RequireFiniteNumber((*distortion)[i], io::IndexName(d_where, i)));
    }
  }
  return in;
}

json IntrinsicsJson(const Intrinsics& in) {
  return json{{"fx", in.fx}, {"fy", in.fy},     {"cx", in.cx},
              {"cy", in.cy}, {"skew", in.skew}, {"distortion", in.distortion}};
}

}  // namespace

std::string_view ToString(SequenceKind kind) {
  switch (kind) {
    case SequenceKind::kFlightPath:
      return "flight_path";
    case SequenceKind::kTurntable:
      return "turntable";
    case SequenceKind::kUnordered:
      return "unordered";
  }
  RAYSPACE_CHECK(false, "unknown SequenceKind");
}

SequenceKind ParseSequenceKind(std::string_view name, std::string_view where) {
  for (SequenceKind kind :
       {SequenceKind::kFlightPath, SequenceKind::kTurntable, SequenceKind::kUnordered}) {
    if (ToString(kind) == name) return kind;
  }
  Fail(where, "expected \"flight_path\", \"turntable\" or \"unordered\", got \"" +
                  std::string(name) + "\"");
}

Camera CameraFromJson(const json& entry, const std::string& where) {
  Camera camera;
  camera.width = static_cast<int>(io::RequireInt(io::RequireField(entry, "width", where),
                                                 where + ".width", 1, limits::kMaxImageSide));
  camera.height = static_cast<int>(io::RequireInt(io::RequireField(entry, "height", where),
                                                  where + ".height", 1, limits::kMaxImageSide));
  camera.intrinsics =
      ReadIntrinsics(io::RequireField(entry, "intrinsics", where), where + ".intrinsics");
  const std::string pose_where = where + ".world_from_cam";
  const Eigen::Matrix4d m =
      Matrix4FromJson(io::RequireField(entry, "world_from_cam", where), pose_where);
  camera.world_from_cam = RigidPoseFromMatrix(m, pose_where);
  ValidateCamera(camera, where);
  return camera;
}

json CameraToJson(const Camera& camera) {
  return json{{"width", camera.width},
              {"height", camera.height},
              {"intrinsics", IntrinsicsJson(camera.intrinsics)},
              {"world_from_cam", MatrixJson(camera.world_from_cam)}};
}

void ValidateCamera(const Camera& camera, std::string_view where) {
  limits::CheckRange(camera.width, 1, limits::kMaxImageSide, io::FieldName(where, "width"));
  limits::CheckRange(camera.height, 1, limits::kMaxImageSide, io::FieldName(where, "height"));
  if (int64_t{camera.width} * camera.height > limits::kMaxImagePixels) {
    Fail(where, "image size " + std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                    " has more than " + std::to_string(limits::kMaxImagePixels) + " pixels");
  }
  const std::string in_where = io::FieldName(where, "intrinsics");
  const Intrinsics& in = camera.intrinsics;
  const auto finite = [&](double value, std::string_view field) {
    if (!std::isfinite(value))
      Fail(io::FieldName(in_where, field), "must be finite, got " + Number(value));
  };
  finite(in.fx, "fx");
  finite(in.fy, "fy");
  finite(in.cx, "cx");
  finite(in.cy, "cy");
  finite(in.skew, "skew");
  if (!(in.fx > 0)) Fail(io::FieldName(in_where, "fx"), "must be > 0, got " + Number(in.fx));
  if (!(in.fy > 0)) Fail(io::FieldName(in_where, "fy"), "must be > 0, got " + Number(in.fy));
  // A principal point more than one image size outside the image is a unit or
  // convention mistake (normalised or millimetre values), not a real camera.
  if (in.cx < -camera.width || in.cx > 2.0 * camera.width) {
    Fail(io::FieldName(in_where, "cx"), "principal point far outside the image (width " +
                                            std::to_string(camera.width) + "), got " +
                                            Number(in.cx));
  }
  if (in.cy < -camera.height || in.cy > 2.0 * camera.height) {
    Fail(io::FieldName(in_where, "cy"), "principal point far outside the image (height " +
                                            std::to_string(camera.height) + "), got " +
                                            Number(in.cy));
  }
  if (std::abs(in.skew) > 10 * in.fx) {
    Fail(io::FieldName(in_where, "skew"), "|skew| must be <= 10 fx, got " + Number(in.skew));
  }
  const std::string d_where = io::FieldName(in_where, "distortion");
  const size_t n = in.distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8) {
    Fail(d_where, "expected 0, 4, 5 or 8 coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6]]), got " +
                      std::to_string(n));
  }
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(in.distortion[i])) Fail(io::IndexName(d_where, i), "must be finite");
  }
  const std::string pose_where = io::FieldName(where, "world_from_cam");
  RigidPoseFromMatrix(camera.world_from_cam.matrix(), pose_where);
}

Sequence SequenceFromJson(const json& root, const fs::path& base_dir_in, std::string_view where,
                          const LoadOptions& options) {
  const fs::path base_dir = fs::absolute(base_dir_in).lexically_normal();
  const std::string top(std::string(where) + ": ");
  if (!root.is_object()) Fail(where, "expected a JSON object with a \"views\" array");
  Sequence sequence;
  if (const json* version = io::OptionalField(root, "version", top)) {
    const int v = io::RequireInt(*version, top + "version");
    if (v != kSequenceVersion) {
      Fail(top + "version", "unsupported version " + std::to_string(v) + " (this build reads " +
                                std::to_string(kSequenceVersion) + ")");
    }
  }
  if (const json* kind = io::OptionalField(root, "kind", top)) {
    sequence.kind = ParseSequenceKind(io::RequireString(*kind, top + "kind"), top + "kind");
  }
  if (const json* turntable = io::OptionalField(root, "turntable", top)) {
    const std::string t_where = top + "turntable";
    if (sequence.kind != SequenceKind::kTurntable) {
      Fail(t_where, "only allowed with \"kind\": \"turntable\"");
    }
    Turntable t;
    t.center = ReadVector3(io::RequireField(*turntable, "center", t_where), t_where + ".center");
    t.axis = ReadVector3(io::RequireField(*turntable, "axis", t_where), t_where + ".axis");
    if (!(t.axis.norm() > 0)) Fail(t_where + ".axis", "must not be zero");
    t.axis.normalize();
    sequence.turntable = t;
  }
  if (const json* metadata = io::OptionalField(root, "metadata", top)) {
    sequence.metadata = *metadata;
  }
  if (const json* points = io::OptionalField(root, "sparse_points", top)) {
    const std::string p_where = top + "sparse_points";
    const json& array = io::RequireArray(*points, p_where);
    if (array.size() > kMaxSparsePoints) {
      Fail(p_where, "at most " + std::to_string(kMaxSparsePoints) + " points, got " +
                        std::to_string(array.size()));
    }
    sequence.sparse_points.reserve(array.size());
    for (size_t i = 0; i < array.size(); ++i) {
      sequence.sparse_points.push_back(ReadVector3(array[i], io::IndexName(p_where, i)));
    }
  }

  const json& views = io::RequireArray(io::RequireField(root, "views", top), top + "views");
  if (static_cast<int64_t>(views.size()) > limits::kMaxViews) {
    Fail(top + "views", "at most " + std::to_string(limits::kMaxViews) + " views, got " +
                            std::to_string(views.size()));
  }
  std::set<std::string> ids;
  sequence.views.reserve(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    const std::string v_where = io::IndexName(top + "views", i);
    const json& entry = views[i];
    View view;
    if (const json* id = io::OptionalField(entry, "id", v_where)) {
      view.id = io::RequireString(*id, v_where + ".id");
      if (view.id.empty()) Fail(v_where + ".id", "must not be empty");
    } else {
      view.id = std::to_string(i);
    }
    if (!ids.insert(view.id).second) Fail(v_where + ".id", "duplicate id \"" + view.id + "\"");

    view.camera = CameraFromJson(entry, v_where);

    view.image =
        ResolvePath(io::RequireField(entry, "image", v_where), base_dir, v_where + ".image");
    if (const json* depth = io::OptionalField(entry, "depth", v_where)) {
      view.depth = ResolvePath(*depth, base_dir, v_where + ".depth");
    }
    if (const json* confidence = io::OptionalField(entry, "confidence", v_where)) {
      view.confidence = ResolvePath(*confidence, base_dir, v_where + ".confidence");
    }
    if (const json* mask = io::OptionalField(entry, "mask", v_where)) {
      view.mask = ResolvePath(*mask, base_dir, v_where + ".mask");
    }
    if (options.check_files) CheckViewFiles(view, v_where);
    sequence.views.push_back(std::move(view));
  }
  if (sequence.kind == SequenceKind::kTurntable && !sequence.turntable) {
    Fail(top + "turntable", "missing (required with \"kind\": \"turntable\")");
  }
  return sequence;
}

void CheckViewFiles(const View& view, std::string_view where) {
  CheckImageFile(view.image, view.camera, std::string(where) + ".image");
  if (view.depth) CheckImageFile(*view.depth, view.camera, std::string(where) + ".depth");
  if (view.confidence) {
    CheckImageFile(*view.confidence, view.camera, std::string(where) + ".confidence");
  }
  if (view.mask) CheckImageFile(*view.mask, view.camera, std::string(where) + ".mask");
}

Sequence LoadSequence(const fs::path& file, const LoadOptions& options) {
  const json root = io::ReadJsonFile(file);
  return SequenceFromJson(root, fs::absolute(file).parent_path(), file.string(), options);
}

json SequenceToJson(const Sequence& sequence, const fs::path& base_dir_in) {
  const fs::path base_dir = fs::absolute(base_dir_in).lexically_normal();
  json root;
  root["version"] = kSequenceVersion;
  root["kind"] = std::string(ToString(sequence.kind));
  if (sequence.turntable) {
    root["turntable"] = json{{"center", Vector3Json(sequence.turntable->center)},
                             {"axis", Vector3Json(sequence.turntable->axis)}};
  }
  root["metadata"] = sequence.metadata.is_null() ? json::object() : sequence.metadata;
  if (!sequence.sparse_points.empty()) {
    json points = json::array();
    for (const Eigen::Vector3d& p : sequence.sparse_points) points.push_back(Vector3Json(p));
    root["sparse_points"] = std::move(points);
  }
  json views = json::array();
  for (const View& view : sequence.views) {
    json entry;
    entry["id"] = view.id;
    entry["image"] = RelativeText(view.image, base_dir);
    if (view.depth) entry["depth"] = RelativeText(*view.depth, base_dir);
    if (view.confidence) entry["confidence"] = RelativeText(*view.confidence, base_dir);
    if (view.mask) entry["mask"] = RelativeText(*view.mask, base_dir);
    entry.update(CameraToJson(view.camera));
    views.push_back(std::move(entry));
  }
  root["views"] = std::move(views);
  return root;
}

void SaveSequence(const Sequence& sequence, const fs::path& file) {
  const std::string where = file.string() + " (to be written)";
  std::set<std::string> ids;
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    const View& view = sequence.views[i];
    const std::string v_where = io::IndexName(where + ": views", i);
    if (view.id.empty()) Fail(v_where + ".id", "must not be empty");
    if (!ids.insert(view.id).second) Fail(v_where + ".id", "duplicate id \"" + view.id + "\"");
    if (view.image.empty()) Fail(v_where + ".image", "empty path");
    ValidateCamera(view.camera, v_where);
  }
  if (sequence.kind == SequenceKind::kTurntable && !sequence.turntable) {
    Fail(where + ": turntable", "missing (required with kind turntable)");
  }
  if (sequence.kind != SequenceKind::kTurntable && sequence.turntable) {
    Fail(where + ": turntable", "only allowed with kind turntable");
  }
  if (sequence.sparse_points.size() > kMaxSparsePoints) {
    Fail(where + ": sparse_points", "at most " + std::to_string(kMaxSparsePoints) + " points");
  }
  for (size_t i = 0; i < sequence.sparse_points.size(); ++i) {
    if (!sequence.sparse_points[i].allFinite()) {
      Fail(io::IndexName(where + ": sparse_points", i), "not finite");
    }
  }
  io::WriteJsonFileAtomic(file, SequenceToJson(sequence, fs::absolute(file).parent_path()));
}

std::vector<std::string> ImportedViewIds(const std::vector<std::string>& names,
                                         std::string_view where) {
  std::vector<std::string> ids;
  std::set<std::string> seen;
  bool unique = true;
  for (const std::string& name : names) {
    ids.push_back(fs::path(name).stem().generic_string());
    unique = seen.insert(ids.back()).second && unique;
  }
  if (unique) return ids;
  ids.clear();
  for (const std::string& name : names) {
    std::string id = fs::path(name).replace_extension().lexically_normal().generic_string();
    while (id.rfind("./", 0) == 0) id.erase(0, 2);
    ids.push_back(id);
  }
  seen.clear();
  for (size_t i = 0; i < ids.size(); ++i) {
    if (!seen.insert(ids[i]).second) {
      throw InputError(std::string(where) + ": images \"" + names[i] +
                       "\" and another have the same view id \"" + ids[i] +
                       "\" (the path without its extension)");
    }
  }
  return ids;
}

std::vector<View> ViewsForCameras(const std::vector<Camera>& cameras, const fs::path& base_dir_in,
                                  bool with_depth) {
  const fs::path base_dir = fs::absolute(base_dir_in).lexically_normal();
  std::vector<View> views;
  views.reserve(cameras.size());
  for (size_t i = 0; i < cameras.size(); ++i) {
    char id[32];
    std::snprintf(id, sizeof(id), "%06zu", i);
    View view;
    view.id = id;
    view.camera = cameras[i];
    view.image = base_dir / "images" / (view.id + ".png");
    if (with_depth) view.depth = base_dir / "depth" / (view.id + ".exr");
    views.push_back(std::move(view));
  }
  return views;
}

}  // namespace rayspace::calib

#include "calib/opencv_yaml.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <string_view>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "base/error.h"
#include "base/limits.h"
#include "calib/filestorage_text.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "io/text_file.h"

namespace rayspace::calib {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// A scalar's number: OpenCV writes "1.", "-2.5e-01", ".Nan" and ".Inf".
bool ParseNumber(const StorageNode& node, double* value) {
  if (node.kind != StorageNode::Kind::kScalar || node.quoted) return false;
  std::string_view text = node.scalar;
  if (text.starts_with('+')) text.remove_prefix(1);
  for (const char* nan : {".nan", ".NaN", ".NAN"}) {
    if (text == nan) {
      *value = std::numeric_limits<double>::quiet_NaN();
      return true;
    }
  }
  const bool negative = text.starts_with('-');
  for (const char* inf : {".inf", ".Inf", ".INF"}) {
    if (text.substr(negative ? 1 : 0) == inf) {
      *value = negative ? -std::numeric_limits<double>::infinity()
                        : std::numeric_limits<double>::infinity();
      return true;
    }
  }
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), *value);
  return error == std::errc() && end == text.data() + text.size() && !text.empty();
}

bool ParseInteger(const StorageNode& node, int64_t* value) {
  if (node.kind != StorageNode::Kind::kScalar || node.quoted) return false;
  std::string_view text = node.scalar;
  if (text.starts_with('+')) text.remove_prefix(1);
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), *value);
  return error == std::errc() && end == text.data() + text.size() && !text.empty();
}

// An "opencv-matrix" member of the top level (rows, cols, dt, data) as CV_64F;
// empty if there is no such member.
cv::Mat ReadMatrixNode(const StorageNode& root, const char* name, const std::string& where) {
  const StorageNode* node = root.Find(name);
  if (!node) return {};
  const std::string what = where + name;
  const std::string expected = ": not a matrix (expected rows, cols, dt and data)";
  if (node->kind != StorageNode::Kind::kMap) throw InputError(what + expected);
  const StorageNode *rows = node->Find("rows"), *cols = node->Find("cols"), *dt = node->Find("dt"),
                    *data = node->Find("data");
  if (!rows || !cols || !dt || !data) throw InputError(what + expected);
  int64_t row_count = 0, col_count = 0;
  if (!ParseInteger(*rows, &row_count) || !ParseInteger(*cols, &col_count))
    throw InputError(what + ": rows and cols must be integers");
  if (dt->kind != StorageNode::Kind::kScalar ||
      !std::set<std::string>{"u", "c", "w", "s", "i", "f", "d", "h", "1u", "1c", "1w", "1s", "1i",
                             "1f", "1d", "1h"}
           .contains(dt->scalar)) {
    throw InputError(what + ".dt: expected a one-channel element type (d, f, i, ...)");
  }
  if (data->kind == StorageNode::Kind::kMap || data->kind == StorageNode::Kind::kEmpty)
    throw InputError(what + ".data: expected numbers");
  const std::vector<StorageNode> single{*data};
  const std::vector<StorageNode>& values =
      data->kind == StorageNode::Kind::kSequence ? data->items : single;
  const auto count = static_cast<int64_t>(values.size());
  if (row_count < 1 || col_count < 1 || row_count > count || col_count > count ||
      row_count * col_count != count) {
    throw InputError(what + ": " + std::to_string(row_count) + "x" + std::to_string(col_count) +
                     " does not fit the " + std::to_string(count) + " numbers of data");
  }
  cv::Mat m(static_cast<int>(row_count), static_cast<int>(col_count), CV_64F);
  for (int64_t i = 0; i < count; ++i) {
    double& value = m.at<double>(static_cast<int>(i));
    if (!ParseNumber(values[i], &value))
      throw InputError(what + ".data[" + std::to_string(i) + "]: not a number");
    if (!std::isfinite(value)) throw InputError(what + ": not finite");
  }
  return m;
}

// The intrinsics of a FileStorage file's top level.
OpenCvIntrinsics ReadIntrinsicsNode(const StorageNode& root, const fs::path& file) {
  const std::string where = file.string() + ": ";
  if (root.kind != StorageNode::Kind::kMap) {
    throw InputError(file.string() +
                     ": expected named matrices (camera_matrix, ...) at the top level, not a " +
                     (root.kind == StorageNode::Kind::kSequence ? "sequence"
                      : root.kind == StorageNode::Kind::kScalar ? "single value"
                                                                : "empty file"));
  }

  OpenCvIntrinsics result;
  const cv::Mat k = ReadMatrixNode(root, "camera_matrix", where);
  if (k.empty()) throw InputError(where + "camera_matrix: missing");
  if (k.rows != 3 || k.cols != 3) {
    throw InputError(where + "camera_matrix: expected 3x3, got " + std::to_string(k.rows) + "x" +
                     std::to_string(k.cols));
  }
  if (std::abs(k.at<double>(1, 0)) > 1e-12 || std::abs(k.at<double>(2, 0)) > 1e-12 ||
      std::abs(k.at<double>(2, 1)) > 1e-12 || std::abs(k.at<double>(2, 2) - 1) > 1e-12) {
    throw InputError(where + "camera_matrix: expected [fx s cx; 0 fy cy; 0 0 1]");
  }
  Intrinsics& in = result.intrinsics;
  in.fx = k.at<double>(0, 0);
  in.skew = k.at<double>(0, 1);
  in.cx = k.at<double>(0, 2);
  in.fy = k.at<double>(1, 1);
  in.cy = k.at<double>(1, 2);
  const cv::Mat d = ReadMatrixNode(root, "distortion_coefficients", where);
  if (!d.empty()) {
    if (d.rows != 1 && d.cols != 1)
      throw InputError(where + "distortion_coefficients: expected a vector");
    const int n = static_cast<int>(d.total());
    if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
      throw InputError(where + "distortion_coefficients: expected 4, 5, 8, 12 or 14 numbers, got " +
                       std::to_string(n));
    }
    for (int i = 8; i < n; ++i) {
      if (d.at<double>(i) != 0) {
        throw InputError(
            where + "distortion_coefficients: thin-prism/tilt terms (index 8+) are not supported");
      }
    }
    for (int i = 0; i < std::min(n, 8); ++i) in.distortion.push_back(d.at<double>(i));
  }
  for (const char* name : {"image_width", "image_height"}) {
    const StorageNode* node = root.Find(name);
    if (!node) continue;
    int64_t value = 0;
    if (!ParseInteger(*node, &value)) throw InputError(where + name + ": expected an integer");
    limits::CheckRange(value, 1, limits::kMaxImageSide, where + name);
    (std::string(name) == "image_width" ? result.width : result.height) = static_cast<int>(value);
  }
  return result;
}

}  // namespace

OpenCvIntrinsics ReadOpenCvIntrinsics(const fs::path& file) {
  std::error_code error;
  if (!fs::is_regular_file(file, error)) throw InputError(file.string() + ": cannot open file");
  std::string extension = file.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == ".gz")
    throw InputError(file.string() + ": compressed FileStorage files are not supported");
  const std::string text = io::ReadTextFile(file);
  return ReadIntrinsicsNode(ParseFileStorageText(text, file), file);
}

void WriteOpenCvIntrinsics(const fs::path& file, const Camera& camera, const json& extra) {
  const std::string extension = file.extension().string();
  std::string text;
  try {
    cv::FileStorage out(extension.empty() ? ".yml" : extension,
                        cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    out << "image_width" << camera.width;
    out << "image_height" << camera.height;
    for (const auto& [key, value] : extra.items()) {
      if (value.is_number_integer()) {
        out << key << io::RequireInt(value, key);
      } else if (value.is_number()) {
        out << key << value.get<double>();
      } else if (value.is_string()) {
        out << key << value.get<std::string>();
      } else if (value.is_array()) {
        std::vector<double> numbers;
        for (const auto& v : value) numbers.push_back(v.get<double>());
        out << key << cv::Mat(numbers, true);
      }
    }
    out << "camera_matrix" << cv::Mat(CameraMatrix(camera.intrinsics));
    std::vector<double> d = camera.intrinsics.distortion;
    if (d.empty()) d.assign(5, 0.0);
    out << "distortion_coefficients" << cv::Mat(d, true);
    text = out.releaseAndGetString();
    if (!text.empty() && text.back() != '\n') text += '\n';
  } catch (const cv::Exception& e) {
    throw InputError(file.string() + ": cannot write as OpenCV FileStorage (" +
                     FirstLine(e.what()) + ")");
  }
  io::WriteTextFileAtomic(file, text);
}

Sequence ImportOpenCv(const fs::path& intrinsics_file, const fs::path& poses_json,
                      const OpenCvImportOptions& options) {
  const OpenCvIntrinsics intrinsics = ReadOpenCvIntrinsics(intrinsics_file);
  const json root = io::ReadJsonFile(poses_json);
  const std::string top = poses_json.string() + ": ";
  const fs::path base_dir = fs::absolute(poses_json).parent_path();
  const json& poses = root.is_array()
                          ? root
                          : io::RequireArray(io::RequireField(root, "poses", top), top + "poses");
  const std::string list_name = root.is_array() ? top : top + "poses";

  Sequence sequence;
  sequence.kind = SequenceKind::kUnordered;
  std::vector<std::string> image_names;
  for (size_t i = 0; i < poses.size(); ++i) {
    const std::string where = io::IndexName(list_name, i);
    const json& entry = poses[i];
    View view;
    const std::string image =
        io::RequireString(io::RequireField(entry, "image", where), where + ".image");
    if (image.empty()) throw InputError(where + ".image: empty");
    view.image =
        (fs::path(image).is_absolute() ? fs::path(image) : base_dir / image).lexically_normal();
    image_names.push_back(image);
    if (const json* id = io::OptionalField(entry, "id", where))
      view.id = io::RequireString(*id, where + ".id");

    Camera& camera = view.camera;
    camera.intrinsics = intrinsics.intrinsics;
    if (intrinsics.width && intrinsics.height) {
      camera.width = *intrinsics.width;
      camera.height = *intrinsics.height;
    } else {
      std::error_code error;
      if (!fs::is_regular_file(view.image, error)) {
        throw InputError(intrinsics_file.string() + ": no image_width/image_height, and " + where +
                         ".image is missing: " + view.image.string());
      }
      const io::ImageHeader header = io::ReadImageHeader(view.image);
      camera.width = header.width;
      camera.height = header.height;
    }

    const json* matrix = io::OptionalField(entry, "world_from_cam", where);
    const json* rvec = io::OptionalField(entry, "rvec", where);
    const json* tvec = io::OptionalField(entry, "tvec", where);
    if ((matrix != nullptr) == (rvec != nullptr || tvec != nullptr)) {
      throw InputError(where + ": give either \"world_from_cam\" or \"rvec\" and \"tvec\"");
    }
    if (matrix) {
      camera.world_from_cam = RigidPoseFromMatrix(
          Matrix4FromJson(*matrix, where + ".world_from_cam"), where + ".world_from_cam");
    } else {
      if (!rvec || !tvec) throw InputError(where + ": \"rvec\" and \"tvec\" go together");
      cv::Vec3d r, t;
      for (int k = 0; k < 3; ++k) {
        const std::string rw = where + ".rvec", tw = where + ".tvec";
        r[k] = io::RequireFiniteNumber(io::RequireArray(*rvec, rw, 3)[k], io::IndexName(rw, k));
        t[k] = io::RequireFiniteNumber(io::RequireArray(*tvec, tw, 3)[k], io::IndexName(tw, k));
      }
      cv::Matx33d rotation;
      cv::Rodrigues(r, rotation);
      Eigen::Matrix3d cam_from_world_r;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) cam_from_world_r(a, b) = rotation(a, b);
      }
      camera.world_from_cam.linear() = cam_from_world_r.transpose();
      camera.world_from_cam.translation() =
          -cam_from_world_r.transpose() * Eigen::Vector3d(t[0], t[1], t[2]);
    }
    ValidateCamera(camera, where);
    if (options.check_files) CheckViewFiles(view, where);
    sequence.views.push_back(std::move(view));
  }
  // Ids: the explicit "id", else the rule of ImportedViewIds.
  const std::vector<std::string> rule_ids = ImportedViewIds(image_names, list_name);
  std::set<std::string> ids;
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    View& view = sequence.views[i];
    if (view.id.empty()) view.id = rule_ids[i];
    if (!ids.insert(view.id).second) {
      throw InputError(io::IndexName(list_name, i) + ".id: duplicate id \"" + view.id + "\"");
    }
  }
  sequence.metadata["source"] = {
      {"format", "opencv"},
      {"intrinsics", fs::absolute(intrinsics_file).lexically_normal().string()},
      {"poses", fs::absolute(poses_json).lexically_normal().string()}};
  return sequence;
}

}  // namespace rayspace::calib

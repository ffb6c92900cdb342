#include "calib/opencv_yaml.h"

#include <cmath>
#include <set>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "base/error.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/json_io.h"

namespace rayspace::calib {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// First line of an OpenCV exception message (they span several lines).
std::string FirstLine(const std::string& text) { return text.substr(0, text.find('\n')); }

cv::Mat ReadMatrixNode(const cv::FileStorage& storage, const char* name, const std::string& where) {
  const cv::FileNode node = storage[name];
  if (node.empty()) return {};
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception& e) {
    throw InputError(where + name + ": not a matrix (" + FirstLine(e.what()) + ")");
  }
  if (m.empty()) throw InputError(where + name + ": not a matrix");
  cv::Mat m64;
  m.convertTo(m64, CV_64F);
  for (int i = 0; i < static_cast<int>(m64.total()); ++i) {
    if (!std::isfinite(m64.at<double>(i))) throw InputError(where + name + ": not finite");
  }
  return m64;
}

}  // namespace

OpenCvIntrinsics ReadOpenCvIntrinsics(const fs::path& file) {
  const std::string where = file.string() + ": ";
  std::error_code error;
  if (!fs::is_regular_file(file, error)) throw InputError(file.string() + ": cannot open file");
  cv::FileStorage storage;
  try {
    storage.open(file.string(), cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw InputError(file.string() + ": not an OpenCV FileStorage file (" + FirstLine(e.what()) + ")");
  }
  if (!storage.isOpened()) throw InputError(file.string() + ": cannot open as OpenCV FileStorage");

  OpenCvIntrinsics result;
  const cv::Mat k = ReadMatrixNode(storage, "camera_matrix", where);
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
  const cv::Mat d = ReadMatrixNode(storage, "distortion_coefficients", where);
  if (!d.empty()) {
    if (d.rows != 1 && d.cols != 1) throw InputError(where + "distortion_coefficients: expected a vector");
    const int n = static_cast<int>(d.total());
    if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
      throw InputError(where + "distortion_coefficients: expected 4, 5, 8, 12 or 14 numbers, got " +
                       std::to_string(n));
    }
    for (int i = 8; i < n; ++i) {
      if (d.at<double>(i) != 0) {
        throw InputError(where + "distortion_coefficients: thin-prism/tilt terms (index 8+) are not supported");
      }
    }
    for (int i = 0; i < std::min(n, 8); ++i) in.distortion.push_back(d.at<double>(i));
  }
  for (const char* name : {"image_width", "image_height"}) {
    const cv::FileNode node = storage[name];
    if (node.empty()) continue;
    if (!node.isInt()) throw InputError(where + name + ": expected an integer");
    const int value = static_cast<int>(node);
    (std::string(name) == "image_width" ? result.width : result.height) = value;
  }
  return result;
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
        out << key << value.get<int>();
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
    throw InputError(file.string() + ": cannot write as OpenCV FileStorage (" + FirstLine(e.what()) + ")");
  }
  io::WriteTextFileAtomic(file, text);
}

Sequence ImportOpenCv(const fs::path& intrinsics_file, const fs::path& poses_json,
                      const OpenCvImportOptions& options) {
  const OpenCvIntrinsics intrinsics = ReadOpenCvIntrinsics(intrinsics_file);
  const json root = io::ReadJsonFile(poses_json);
  const std::string top = poses_json.string() + ": ";
  const fs::path base_dir = fs::absolute(poses_json).parent_path();
  const json& poses =
      root.is_array() ? root : io::RequireArray(io::RequireField(root, "poses", top), top + "poses");
  const std::string list_name = root.is_array() ? top : top + "poses";

  Sequence sequence;
  sequence.kind = SequenceKind::kUnordered;
  std::set<std::string> ids;
  for (size_t i = 0; i < poses.size(); ++i) {
    const std::string where = io::IndexName(list_name, i);
    const json& entry = poses[i];
    View view;
    const std::string image = io::RequireString(io::RequireField(entry, "image", where), where + ".image");
    if (image.empty()) throw InputError(where + ".image: empty");
    view.image = (fs::path(image).is_absolute() ? fs::path(image) : base_dir / image).lexically_normal();
    view.id = std::to_string(i);
    if (const json* id = io::OptionalField(entry, "id", where)) view.id = io::RequireString(*id, where + ".id");
    if (!ids.insert(view.id).second) throw InputError(where + ".id: duplicate id \"" + view.id + "\"");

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
      camera.world_from_cam = RigidPoseFromMatrix(Matrix4FromJson(*matrix, where + ".world_from_cam"),
                                                  where + ".world_from_cam");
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
      camera.world_from_cam.translation() = -cam_from_world_r.transpose() * Eigen::Vector3d(t[0], t[1], t[2]);
    }
    ValidateCamera(camera, where);
    if (options.check_files) CheckViewFiles(view, where);
    sequence.views.push_back(std::move(view));
  }
  sequence.metadata["source"] = {{"format", "opencv"},
                                 {"intrinsics", fs::absolute(intrinsics_file).lexically_normal().string()},
                                 {"poses", fs::absolute(poses_json).lexically_normal().string()}};
  return sequence;
}

}  // namespace rayspace::calib

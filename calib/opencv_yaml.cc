#include "calib/opencv_yaml.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <set>
#include <string_view>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "base/error.h"
#include "base/limits.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/json_io.h"

namespace rayspace::calib {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

cv::Mat ReadMatrixNode(const cv::FileStorage& storage, const char* name, const std::string& where) {
  // The top level is a map (checked after opening); OpenCV asserts otherwise.
  const cv::FileNode node = storage.root()[name];
  if (node.empty()) return {};
  // OpenCV allocates rows x cols before it reads the data, so a header claiming a
  // huge matrix is refused here: it may not claim more elements than data holds.
  const std::string expected = ": not a matrix (expected rows, cols, dt and data)";
  if (!node.isMap()) throw InputError(where + name + expected);
  const cv::FileNode rows = node["rows"], cols = node["cols"], data = node["data"];
  if (!rows.isInt() || !cols.isInt() || data.empty()) throw InputError(where + name + expected);
  const int64_t row_count = static_cast<int>(rows), col_count = static_cast<int>(cols);
  const int64_t values = data.isSeq() ? static_cast<int64_t>(data.size()) : 1;
  if (row_count < 1 || col_count < 1 || row_count * col_count > values) {
    throw InputError(where + name + ": " + std::to_string(row_count) + "x" +
                     std::to_string(col_count) + " does not fit the " + std::to_string(values) +
                     " numbers of data");
  }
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

[[noreturn]] void TooDeep(const fs::path& file, size_t line) {
  throw InputError(file.string() + ":" + std::to_string(line) + ": nested deeper than " +
                   std::to_string(limits::kMaxNestingDepth) + " levels");
}

// OpenCV's FileStorage parsers recurse once per nesting level, so a file nested
// tens of thousands of levels deep overflows the stack. This linear scan bounds
// the depth first: XML elements; or, for YAML and JSON, flow brackets outside
// quotes and comments plus YAML block levels (indentation and "- " items).
void CheckFileStorageNesting(const std::string& text, const fs::path& file) {
  const int max_depth = limits::kMaxNestingDepth;
  const size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return;
  size_t line = 1;
  if (text[first] == '<') {
    int depth = 0;
    for (size_t i = first; i < text.size(); ++i) {
      if (text[i] == '\n') ++line;
      if (text[i] != '<' || i + 1 >= text.size()) continue;
      const char next = text[i + 1];
      if (next == '/') {
        if (depth > 0) --depth;
      } else if (next != '?' && next != '!') {
        const size_t close = text.find('>', i);
        if (close == std::string::npos) return;  // OpenCV reports the syntax error
        if (text[close - 1] != '/' && ++depth > max_depth) TooDeep(file, line);
      }
    }
    return;
  }
  int flow = 0;                // open [ and { (may span lines)
  std::vector<size_t> blocks;  // indentation of the open YAML block levels
  bool in_double = false, in_single = false;
  size_t begin = 0;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::string_view row(text.data() + begin, end - begin);
    size_t i = 0;
    if (flow == 0 && !in_double && !in_single) {
      while (i < row.size() && (row[i] == ' ' || row[i] == '\t')) ++i;
      const bool blank = i == row.size() || row[i] == '#' || row[i] == '\r';
      if (!blank) {
        while (!blocks.empty() && blocks.back() >= i) blocks.pop_back();
        blocks.push_back(i);
        // "- - - x": each dash opens one more level.
        while (i + 1 < row.size() && row[i] == '-' && (row[i + 1] == ' ' || row[i + 1] == '\t')) {
          i += 2;
          while (i < row.size() && (row[i] == ' ' || row[i] == '\t')) ++i;
          blocks.push_back(i);
        }
        if (static_cast<int>(blocks.size()) > max_depth) TooDeep(file, line);
      }
    }
    for (; i < row.size(); ++i) {
      const char c = row[i];
      if (in_double) {
        if (c == '\\') {
          ++i;
        } else if (c == '"') {
          in_double = false;
        }
      } else if (in_single) {
        if (c == '\'') in_single = false;
      } else if (c == '"') {
        in_double = true;
      } else if (c == '\'') {
        in_single = true;
      } else if (c == '#' && (i == 0 || row[i - 1] == ' ' || row[i - 1] == '\t')) {
        break;  // comment to the end of the line
      } else if (c == '[' || c == '{') {
        if (static_cast<int>(blocks.size()) + ++flow > max_depth) TooDeep(file, line);
      } else if ((c == ']' || c == '}') && flow > 0) {
        --flow;
      }
    }
    begin = end + 1;
    ++line;
  }
}

}  // namespace

namespace {

// The intrinsics of a FileStorage file that passed the checks above.
OpenCvIntrinsics ReadCheckedFileStorage(const fs::path& file, const std::string& where) {
  cv::FileStorage storage;
  try {
    storage.open(file.string(), cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw InputError(where + "not an OpenCV FileStorage file (" + FirstLine(e.what()) + ")");
  }
  if (!storage.isOpened()) throw InputError(file.string() + ": cannot open as OpenCV FileStorage");
  if (!storage.root().isMap()) {
    throw InputError(file.string() +
                     ": expected named matrices (camera_matrix, ...) at the top level, not a " +
                     (storage.root().isSeq() ? "sequence" : "single value"));
  }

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
    const cv::FileNode node = storage.root()[name];
    if (node.empty()) continue;
    if (!node.isInt()) throw InputError(where + name + ": expected an integer");
    const int value = static_cast<int>(node);
    limits::CheckRange(value, 1, limits::kMaxImageSide, where + name);
    (std::string(name) == "image_width" ? result.width : result.height) = value;
  }
  return result;
}

}  // namespace

OpenCvIntrinsics ReadOpenCvIntrinsics(const fs::path& file) {
  const std::string where = file.string() + ": ";
  std::error_code error;
  if (!fs::is_regular_file(file, error)) throw InputError(file.string() + ": cannot open file");
  {
    std::string extension = file.extension().string();
    for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    // OpenCV would decompress these itself, past the nesting check below.
    if (extension == ".gz")
      throw InputError(file.string() + ": compressed FileStorage files are not supported");
    const auto size = fs::file_size(file, error);
    if (error || static_cast<int64_t>(size) > limits::kMaxTextFileBytes) {
      throw InputError(file.string() + ": cannot read, or larger than " +
                       std::to_string(limits::kMaxTextFileBytes) + " bytes");
    }
    std::ifstream in(file, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in && !in.eof()) throw InputError(file.string() + ": cannot read file");
    CheckFileStorageNesting(text, file);
  }
  // OpenCV's parser and accessors throw cv::Exception, and standard exceptions
  // (std::length_error, std::bad_alloc, ...) too, on malformed input: all of them
  // are input errors here.
  try {
    return ReadCheckedFileStorage(file, where);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(where + "not a readable OpenCV FileStorage file (" + FirstLine(e.what()) +
                     ")");
  }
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

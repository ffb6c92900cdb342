#include "calib/colmap.h"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include "base/error.h"
#include "io/atomic_file.h"
#include "io/text_file.h"

namespace rayspace::calib {
namespace {

namespace fs = std::filesystem;

struct ModelInfo {
  const char* name;
  int id;  // COLMAP's model_id in .bin files
  int num_params;
  bool supported;
};

// COLMAP's camera model table (src/base/camera_models.h).
constexpr ModelInfo kModels[] = {
    {"SIMPLE_PINHOLE", 0, 3, true},
    {"PINHOLE", 1, 4, true},
    {"SIMPLE_RADIAL", 2, 4, true},
    {"RADIAL", 3, 5, true},
    {"OPENCV", 4, 8, true},
    {"OPENCV_FISHEYE", 5, 8, false},
    {"FULL_OPENCV", 6, 12, true},
    {"FOV", 7, 5, false},
    {"SIMPLE_RADIAL_FISHEYE", 8, 4, false},
    {"RADIAL_FISHEYE", 9, 5, false},
    {"THIN_PRISM_FISHEYE", 10, 12, false},
};

const ModelInfo* ModelByName(std::string_view name) {
  for (const ModelInfo& m : kModels) {
    if (name == m.name) return &m;
  }
  return nullptr;
}
const ModelInfo* ModelById(int64_t id) {
  for (const ModelInfo& m : kModels) {
    if (id == m.id) return &m;
  }
  return nullptr;
}

struct ColmapCamera {
  const ModelInfo* model = nullptr;
  int64_t width = 0, height = 0;
  std::vector<double> params;
  std::string where;
};

struct ColmapImage {
  Eigen::Quaterniond cam_from_world_rotation;
  Eigen::Vector3d cam_from_world_translation;
  int64_t camera_id = 0;
  std::string name;
  std::string where;
};

[[noreturn]] void Fail(const std::string& where, const std::string& what) {
  throw InputError(where + ": " + what);
}

void CheckModel(const ModelInfo* model, const std::string& model_text, const std::string& where) {
  if (model == nullptr) Fail(where, "unknown camera model " + model_text);
  if (!model->supported) {
    Fail(where,
         std::string("camera model ") + model->name +
             " is not supported (use SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV or "
             "FULL_OPENCV)");
  }
}

// The camera as rayspace intrinsics. Principal point: COLMAP's +0.5 convention
// converted by FromCornerPixelConvention, nowhere else.
Camera ToCamera(const ColmapCamera& c) {
  const std::vector<double>& p = c.params;
  Intrinsics in;
  Eigen::Vector2d principal;
  const std::string name = c.model->name;
  if (name == "SIMPLE_PINHOLE" || name == "SIMPLE_RADIAL" || name == "RADIAL") {
    in.fx = in.fy = p[0];
    principal = {p[1], p[2]};
    if (name == "SIMPLE_RADIAL") in.distortion = {p[3], 0, 0, 0};
    if (name == "RADIAL") in.distortion = {p[3], p[4], 0, 0};
  } else {  // PINHOLE, OPENCV, FULL_OPENCV: fx fy cx cy [k1 k2 p1 p2 [k3 k4 k5 k6]]
    in.fx = p[0];
    in.fy = p[1];
    principal = {p[2], p[3]};
    in.distortion.assign(p.begin() + 4, p.end());
  }
  const Eigen::Vector2d pp = FromCornerPixelConvention(principal);
  in.cx = pp.x();
  in.cy = pp.y();
  Camera camera;
  if (c.width <= 0 || c.height <= 0 || c.width > (1 << 30) || c.height > (1 << 30)) {
    Fail(c.where,
         "impossible image size " + std::to_string(c.width) + "x" + std::to_string(c.height));
  }
  camera.width = static_cast<int>(c.width);
  camera.height = static_cast<int>(c.height);
  camera.intrinsics = in;
  return camera;
}

// --- Text ---------------------------------------------------------------------

double ParseDouble(const std::string& token, const std::string& where) {
  double value = 0;
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  if (result.ec != std::errc() || result.ptr != end || !std::isfinite(value)) {
    Fail(where, "expected a finite number, got \"" + token + "\"");
  }
  return value;
}

int64_t ParseInt(const std::string& token, const std::string& where) {
  int64_t value = 0;
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  if (result.ec != std::errc() || result.ptr != end)
    Fail(where, "expected an integer, got \"" + token + "\"");
  return value;
}

std::vector<std::string> Tokens(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> tokens;
  for (std::string token; in >> token;) tokens.push_back(token);
  return tokens;
}

// Lines of a text file (at most limits::kMaxTextFileBytes), '\r' stripped.
std::vector<std::string> ReadLines(const fs::path& path) {
  std::istringstream in(io::ReadTextFile(path));
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

// Of `count` points, every Stride(count)-th is kept (the first among them): at
// most kMaxSparsePoints, evenly spread over the file's order.
uint64_t Stride(uint64_t count) {
  return std::max<uint64_t>(1, (count + kMaxSparsePoints - 1) / kMaxSparsePoints);
}

bool IsComment(const std::string& line) {
  const size_t first = line.find_first_not_of(" \t");
  return first != std::string::npos && line[first] == '#';
}
bool IsBlank(const std::string& line) { return line.find_first_not_of(" \t") == std::string::npos; }

std::map<int64_t, ColmapCamera> ReadCamerasText(const fs::path& path) {
  std::map<int64_t, ColmapCamera> cameras;
  const auto lines = ReadLines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    if (IsComment(lines[i]) || IsBlank(lines[i])) continue;
    const std::string where = path.string() + ":" + std::to_string(i + 1);
    const auto tokens = Tokens(lines[i]);
    if (tokens.size() < 4) Fail(where, "expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]");
    ColmapCamera camera;
    camera.where = where + " (camera " + tokens[0] + ")";
    const int64_t id = ParseInt(tokens[0], where + ": CAMERA_ID");
    camera.model = ModelByName(tokens[1]);
    CheckModel(camera.model, tokens[1], camera.where + ": MODEL");
    camera.width = ParseInt(tokens[2], where + ": WIDTH");
    camera.height = ParseInt(tokens[3], where + ": HEIGHT");
    if (static_cast<int>(tokens.size()) != 4 + camera.model->num_params) {
      Fail(where + ": PARAMS", std::string(camera.model->name) + " needs " +
                                   std::to_string(camera.model->num_params) + " parameters, got " +
                                   std::to_string(tokens.size() - 4));
    }
    for (size_t k = 4; k < tokens.size(); ++k) {
      camera.params.push_back(
          ParseDouble(tokens[k], where + ": PARAMS[" + std::to_string(k - 4) + "]"));
    }
    if (!cameras.emplace(id, camera).second)
      Fail(where + ": CAMERA_ID", "duplicate camera id " + tokens[0]);
  }
  return cameras;
}

std::vector<ColmapImage> ReadImagesText(const fs::path& path) {
  std::vector<ColmapImage> images;
  const auto lines = ReadLines(path);
  // Each image is two lines: the header, then its 2D points (possibly empty).
  for (size_t i = 0; i < lines.size(); ++i) {
    if (IsComment(lines[i]) || IsBlank(lines[i])) continue;
    const std::string where = path.string() + ":" + std::to_string(i + 1);
    const auto tokens = Tokens(lines[i]);
    if (tokens.size() < 10) Fail(where, "expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
    ColmapImage image;
    image.where = where + " (image " + tokens[0] + ")";
    ParseInt(tokens[0], where + ": IMAGE_ID");
    double q[4], t[3];
    const char* q_names[] = {"QW", "QX", "QY", "QZ"};
    const char* t_names[] = {"TX", "TY", "TZ"};
    for (int k = 0; k < 4; ++k) q[k] = ParseDouble(tokens[1 + k], where + ": " + q_names[k]);
    for (int k = 0; k < 3; ++k) t[k] = ParseDouble(tokens[5 + k], where + ": " + t_names[k]);
    image.cam_from_world_rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    image.cam_from_world_translation = Eigen::Vector3d(t[0], t[1], t[2]);
    image.camera_id = ParseInt(tokens[8], where + ": CAMERA_ID");
    // The name is the rest of the line (it may contain spaces).
    std::istringstream in(lines[i]);
    std::string skip;
    for (int k = 0; k < 9; ++k) in >> skip;
    std::string name;
    std::getline(in, name);
    name.erase(0, name.find_first_not_of(" \t"));
    name.erase(name.find_last_not_of(" \t") + 1);
    image.name = name;
    images.push_back(image);
    ++i;  // skip the POINTS2D line
  }
  return images;
}

// POINT3D_ID X Y Z R G B ERROR TRACK[]: the positions only.
std::vector<Eigen::Vector3d> ReadPointsText(const fs::path& path) {
  std::vector<Eigen::Vector3d> points;
  const auto lines = ReadLines(path);
  const auto data = [&](size_t i) { return !IsComment(lines[i]) && !IsBlank(lines[i]); };
  uint64_t count = 0;
  for (size_t i = 0; i < lines.size(); ++i) count += data(i);
  const uint64_t stride = Stride(count);
  uint64_t index = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (!data(i)) continue;
    const std::string where = path.string() + ":" + std::to_string(i + 1);
    const auto tokens = Tokens(lines[i]);
    if (tokens.size() < 8) Fail(where, "expected POINT3D_ID X Y Z R G B ERROR TRACK[]");
    ParseInt(tokens[0], where + ": POINT3D_ID");
    const Eigen::Vector3d p(ParseDouble(tokens[1], where + ": X"),
                            ParseDouble(tokens[2], where + ": Y"),
                            ParseDouble(tokens[3], where + ": Z"));
    if (index++ % stride == 0) points.push_back(p);
  }
  return points;
}

// --- Binary (little-endian, as COLMAP writes it) --------------------------------

class BinaryReader {
 public:
  explicit BinaryReader(const fs::path& path) : path_(path) {
    std::error_code error;
    const auto size = fs::file_size(path, error);
    if (!error && static_cast<int64_t>(size) > kMaxColmapBinaryBytes) {
      Fail(path.string(), "larger than " + std::to_string(kMaxColmapBinaryBytes) + " bytes");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path.string() + ": cannot open file");
    data_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  template <typename T>
  T Read(const std::string& what) {
    if (data_.size() - offset_ < sizeof(T)) {
      Fail(path_.string(), "truncated at byte " + std::to_string(offset_) + " reading " + what);
    }
    T value;
    std::memcpy(&value, data_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  std::string ReadString(const std::string& what) {
    const void* end = std::memchr(data_.data() + offset_, '\0', data_.size() - offset_);
    if (end == nullptr)
      Fail(path_.string(), "truncated at byte " + std::to_string(offset_) + " reading " + what);
    const char* begin = data_.data() + offset_;
    std::string text(begin, static_cast<const char*>(end));
    offset_ += text.size() + 1;
    return text;
  }
  void Skip(uint64_t bytes, const std::string& what) {
    if (data_.size() - offset_ < bytes) {
      Fail(path_.string(), "truncated at byte " + std::to_string(offset_) + " reading " + what);
    }
    offset_ += bytes;
  }
  bool AtEnd() const { return offset_ == data_.size(); }
  size_t offset() const { return offset_; }

 private:
  fs::path path_;
  std::vector<char> data_;
  size_t offset_ = 0;
};

std::map<int64_t, ColmapCamera> ReadCamerasBinary(const fs::path& path) {
  BinaryReader in(path);
  std::map<int64_t, ColmapCamera> cameras;
  const uint64_t count = in.Read<uint64_t>("the camera count");
  for (uint64_t i = 0; i < count; ++i) {
    const std::string record = "camera record " + std::to_string(i);
    ColmapCamera camera;
    const int64_t id = in.Read<uint32_t>(record + " CAMERA_ID");
    const int32_t model_id = in.Read<int32_t>(record + " MODEL");
    camera.where = path.string() + ": " + record + " (camera " + std::to_string(id) + ")";
    camera.model = ModelById(model_id);
    CheckModel(camera.model, "id " + std::to_string(model_id), camera.where + ": MODEL");
    camera.width = static_cast<int64_t>(in.Read<uint64_t>(record + " WIDTH"));
    camera.height = static_cast<int64_t>(in.Read<uint64_t>(record + " HEIGHT"));
    for (int k = 0; k < camera.model->num_params; ++k) {
      const double value = in.Read<double>(record + " PARAMS");
      if (!std::isfinite(value))
        Fail(camera.where + ": PARAMS[" + std::to_string(k) + "]", "not finite");
      camera.params.push_back(value);
    }
    if (!cameras.emplace(id, camera).second) Fail(camera.where, "duplicate camera id");
  }
  if (!in.AtEnd())
    Fail(path.string(), "unexpected data after " + std::to_string(count) + " cameras");
  return cameras;
}

std::vector<ColmapImage> ReadImagesBinary(const fs::path& path) {
  BinaryReader in(path);
  std::vector<ColmapImage> images;
  const uint64_t count = in.Read<uint64_t>("the image count");
  for (uint64_t i = 0; i < count; ++i) {
    const std::string record = "image record " + std::to_string(i);
    ColmapImage image;
    const uint32_t id = in.Read<uint32_t>(record + " IMAGE_ID");
    image.where = path.string() + ": " + record + " (image " + std::to_string(id) + ")";
    double q[4], t[3];
    for (double& v : q) v = in.Read<double>(record + " quaternion");
    for (double& v : t) v = in.Read<double>(record + " translation");
    for (double v : q) {
      if (!std::isfinite(v)) Fail(image.where + ": quaternion", "not finite");
    }
    for (double v : t) {
      if (!std::isfinite(v)) Fail(image.where + ": translation", "not finite");
    }
    image.cam_from_world_rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    image.cam_from_world_translation = Eigen::Vector3d(t[0], t[1], t[2]);
    image.camera_id = in.Read<uint32_t>(record + " CAMERA_ID");
    image.name = in.ReadString(record + " NAME");
    const uint64_t points = in.Read<uint64_t>(record + " POINTS2D count");
    if (points > (uint64_t(1) << 40)) Fail(image.where, "impossible 2D point count");
    in.Skip(points * (2 * sizeof(double) + sizeof(uint64_t)), record + " POINTS2D");
    images.push_back(image);
  }
  if (!in.AtEnd())
    Fail(path.string(), "unexpected data after " + std::to_string(count) + " images");
  return images;
}

std::vector<Eigen::Vector3d> ReadPointsBinary(const fs::path& path) {
  BinaryReader in(path);
  std::vector<Eigen::Vector3d> points;
  const uint64_t count = in.Read<uint64_t>("the point count");
  const uint64_t stride = Stride(count);
  for (uint64_t i = 0; i < count; ++i) {
    const std::string record = "point record " + std::to_string(i);
    in.Read<uint64_t>(record + " POINT3D_ID");
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p[k] = in.Read<double>(record + " XYZ");
    if (!p.allFinite()) Fail(path.string() + ": " + record + ": XYZ", "not finite");
    in.Skip(3 + sizeof(double), record + " RGB and ERROR");
    const uint64_t track = in.Read<uint64_t>(record + " track length");
    if (track > (uint64_t(1) << 40)) Fail(path.string() + ": " + record, "impossible track length");
    in.Skip(track * 2 * sizeof(uint32_t), record + " TRACK");
    if (i % stride == 0) points.push_back(p);
  }
  if (!in.AtEnd())
    Fail(path.string(), "unexpected data after " + std::to_string(count) + " points");
  return points;
}

fs::path DefaultImageDir(const fs::path& model_dir) {
  for (const fs::path& candidate :
       {model_dir / "images", model_dir / ".." / "images", model_dir / ".." / ".." / "images"}) {
    std::error_code error;
    if (fs::is_directory(candidate, error)) return fs::absolute(candidate).lexically_normal();
  }
  return fs::absolute(model_dir).lexically_normal();
}

}  // namespace

Sequence ImportColmap(const fs::path& model_dir, const ColmapImportOptions& options) {
  std::error_code error;
  if (!fs::is_directory(model_dir, error)) throw InputError(model_dir.string() + ": not a folder");
  std::map<int64_t, ColmapCamera> cameras;
  std::vector<ColmapImage> images;
  std::vector<Eigen::Vector3d> points;
  if (fs::exists(model_dir / "cameras.txt") || fs::exists(model_dir / "images.txt")) {
    cameras = ReadCamerasText(model_dir / "cameras.txt");
    images = ReadImagesText(model_dir / "images.txt");
    if (fs::exists(model_dir / "points3D.txt")) points = ReadPointsText(model_dir / "points3D.txt");
  } else if (fs::exists(model_dir / "cameras.bin") || fs::exists(model_dir / "images.bin")) {
    cameras = ReadCamerasBinary(model_dir / "cameras.bin");
    images = ReadImagesBinary(model_dir / "images.bin");
    if (fs::exists(model_dir / "points3D.bin"))
      points = ReadPointsBinary(model_dir / "points3D.bin");
  } else {
    throw InputError(model_dir.string() +
                     ": no COLMAP model (cameras.txt + images.txt or cameras.bin + images.bin)");
  }
  const fs::path image_dir = options.image_dir.empty()
                                 ? DefaultImageDir(model_dir)
                                 : fs::absolute(options.image_dir).lexically_normal();

  std::sort(images.begin(), images.end(),
            [](const ColmapImage& a, const ColmapImage& b) { return a.name < b.name; });
  Sequence sequence;
  sequence.kind = SequenceKind::kUnordered;
  std::set<std::string> names;
  std::vector<std::string> image_names;
  for (const ColmapImage& image : images) image_names.push_back(image.name);
  const std::vector<std::string> ids = ImportedViewIds(image_names, model_dir.string());
  for (size_t index = 0; index < images.size(); ++index) {
    const ColmapImage& image = images[index];
    if (image.name.empty()) Fail(image.where + ": NAME", "empty");
    if (!names.insert(image.name).second)
      Fail(image.where + ": NAME", "duplicate image name " + image.name);
    const auto camera_it = cameras.find(image.camera_id);
    if (camera_it == cameras.end()) {
      Fail(image.where + ": CAMERA_ID",
           "no camera " + std::to_string(image.camera_id) + " in the model");
    }
    const double q_norm = image.cam_from_world_rotation.norm();
    if (!(q_norm > 1e-6)) Fail(image.where + ": quaternion", "zero quaternion");
    View view;
    view.id = ids[index];
    view.camera = ToCamera(camera_it->second);
    const Eigen::Matrix3d r = image.cam_from_world_rotation.normalized().toRotationMatrix();
    view.camera.world_from_cam.linear() = r.transpose();
    view.camera.world_from_cam.translation() = -r.transpose() * image.cam_from_world_translation;
    ValidateCamera(view.camera, camera_it->second.where + " ");
    view.image = (image_dir / image.name).lexically_normal();
    if (options.check_files) CheckViewFiles(view, image.where);
    sequence.views.push_back(std::move(view));
  }
  sequence.sparse_points = std::move(points);
  sequence.metadata["source"] = {{"format", "colmap"},
                                 {"model", fs::absolute(model_dir).lexically_normal().string()}};
  return sequence;
}

void WriteColmapText(const Sequence& sequence, const fs::path& image_dir,
                     const fs::path& model_dir) {
  std::ostringstream cameras, images;
  cameras << std::setprecision(17) << "# Camera list written by rayspace\n";
  images << std::setprecision(17) << "# Image list written by rayspace\n";
  const fs::path base = fs::absolute(image_dir).lexically_normal();
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    const View& view = sequence.views[i];
    const Intrinsics& in = view.camera.intrinsics;
    if (in.skew != 0) {
      throw InputError("views[" + std::to_string(i) +
                       "].intrinsics.skew: COLMAP models have no skew");
    }
    const Eigen::Vector2d pp = ToCornerPixelConvention(Eigen::Vector2d(in.cx, in.cy));
    const auto k = PaddedDistortion(in.distortion);
    cameras << i + 1 << " ";
    if (in.distortion.empty()) {
      cameras << "PINHOLE " << view.camera.width << " " << view.camera.height << " " << in.fx << " "
              << in.fy << " " << pp.x() << " " << pp.y();
    } else {
      const int n = in.distortion.size() == 4 ? 4 : 8;
      cameras << (n == 4 ? "OPENCV " : "FULL_OPENCV ") << view.camera.width << " "
              << view.camera.height << " " << in.fx << " " << in.fy << " " << pp.x() << " "
              << pp.y();
      for (int c = 0; c < n; ++c) cameras << " " << k[c];
    }
    cameras << "\n";
    const Eigen::Isometry3d cam_from_world = view.camera.world_from_cam.inverse();
    const Eigen::Quaterniond q(cam_from_world.linear());
    const Eigen::Vector3d t = cam_from_world.translation();
    const fs::path name = fs::absolute(view.image).lexically_normal().lexically_relative(base);
    images << i + 1 << " " << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << " " << t.x()
           << " " << t.y() << " " << t.z() << " " << i + 1 << " " << name.generic_string()
           << "\n\n";
  }
  io::EnsureDirectory(model_dir);
  io::WriteTextFileAtomic(model_dir / "cameras.txt", cameras.str());
  io::WriteTextFileAtomic(model_dir / "images.txt", images.str());
  io::WriteTextFileAtomic(model_dir / "points3D.txt",
                          "# 3D point list written by rayspace (empty)\n");
}

}  // namespace rayspace::calib

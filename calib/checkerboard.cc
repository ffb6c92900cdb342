#include "calib/checkerboard.h"

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <set>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "base/limits.h"
#include "calib/opencv_yaml.h"
#include "io/image_io.h"

namespace rayspace::calib {
namespace {

namespace fs = std::filesystem;

struct Detection {
  bool read = false;
  bool found = false;
  cv::Size size;
  std::vector<cv::Point2f> corners;
  std::string error;
  std::string fatal;  // an option OpenCV refused for this image: the run's error
};

Detection DetectBoard(const fs::path& path, const CheckerboardOptions& options) {
  Detection d;
  cv::Mat image;
  try {
    image = io::ReadImage(path, io::PixelType::kUint8);
  } catch (const InputError& e) {
    d.error = e.what();
    return d;
  }
  d.read = true;
  d.size = image.size();
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_RGB2GRAY);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, gray, cv::COLOR_RGBA2GRAY);
  } else if (image.channels() == 1) {
    gray = image;
  } else {
    d.read = false;
    d.error = path.string() + ": expected a grey, RGB or RGBA image";
    return d;
  }
  // cornerSubPix needs its whole search window inside the image.
  if (2 * options.subpixel_window + 5 >= std::min(gray.cols, gray.rows)) {
    d.fatal = "--subpixel-window: " + std::to_string(options.subpixel_window) +
              " is too large for " + path.string() + " (" + std::to_string(gray.cols) + "x" +
              std::to_string(gray.rows) + ")";
    return d;
  }
  const cv::Size board(options.board_width, options.board_height);
  try {
    // The flags and refinement of OpenCV's calibration sample.
    d.found = cv::findChessboardCorners(
        gray, board, d.corners,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_FAST_CHECK | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (d.found) {
      cv::cornerSubPix(
          gray, d.corners, cv::Size(options.subpixel_window, options.subpixel_window),
          cv::Size(-1, -1),
          cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.0001));
    }
  } catch (const cv::Exception& e) {
    d.fatal =
        path.string() + ": OpenCV could not search it for a board (" + FirstLine(e.what()) + ")";
  }
  return d;
}

struct Calibration {
  cv::Mat camera_matrix, distortion;
  std::vector<cv::Mat> rvecs, tvecs;
  double rms = 0;
  std::vector<double> view_rms;
};

Calibration Calibrate(const std::vector<std::vector<cv::Point2f>>& image_points, cv::Size size,
                      const CheckerboardOptions& options) {
  std::vector<cv::Point3f> board;
  for (int j = 0; j < options.board_height; ++j) {
    for (int i = 0; i < options.board_width; ++i) {
      board.emplace_back(static_cast<float>(i * options.square_size),
                         static_cast<float>(j * options.square_size), 0.f);
    }
  }
  const std::vector<std::vector<cv::Point3f>> object_points(image_points.size(), board);
  Calibration c;
  c.camera_matrix = cv::Mat::eye(3, 3, CV_64F);
  int flags = cv::CALIB_USE_LU;
  if (options.fix_aspect_ratio) {
    flags |= cv::CALIB_FIX_ASPECT_RATIO;
    c.camera_matrix.at<double>(0, 0) = options.aspect_ratio;  // only fx/fy is used
  }
  if (options.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  if (options.fix_principal_point) flags |= cv::CALIB_FIX_PRINCIPAL_POINT;
  if (options.distortion_terms == 4) flags |= cv::CALIB_FIX_K3;
  if (options.distortion_terms == 8) flags |= cv::CALIB_RATIONAL_MODEL;
  c.distortion = cv::Mat::zeros(options.distortion_terms == 8 ? 8 : 5, 1, CV_64F);
  try {
    c.rms = cv::calibrateCamera(object_points, image_points, size, c.camera_matrix, c.distortion,
                                c.rvecs, c.tvecs, flags);
  } catch (const cv::Exception& e) {
    throw InputError("checkerboard: OpenCV could not calibrate with these options (" +
                     FirstLine(e.what()) + ")");
  }
  if (!std::isfinite(c.rms) || !cv::checkRange(c.camera_matrix) || !cv::checkRange(c.distortion)) {
    throw InputError("checkerboard: the calibration did not converge (non-finite result)");
  }
  for (size_t v = 0; v < image_points.size(); ++v) {
    std::vector<cv::Point2f> projected;
    cv::projectPoints(board, c.rvecs[v], c.tvecs[v], c.camera_matrix, c.distortion, projected);
    double sum = 0;
    for (size_t k = 0; k < board.size(); ++k) {
      const cv::Point2f e = projected[k] - image_points[v][k];
      sum += e.dot(e);
    }
    c.view_rms.push_back(std::sqrt(sum / board.size()));
  }
  return c;
}

std::string Fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

}  // namespace

std::vector<fs::path> ExpandImagePatterns(const std::vector<std::string>& patterns) {
  std::set<fs::path> files;
  for (const std::string& pattern : patterns) {
    if (pattern.find_first_of("*?[") == std::string::npos) {
      std::error_code error;
      if (!fs::is_regular_file(pattern, error))
        throw InputError("--images: " + pattern + ": file not found");
      files.insert(fs::path(pattern));
      continue;
    }
    glob_t matches{};
    const int status = glob(pattern.c_str(), 0, nullptr, &matches);
    if (status == 0) {
      for (size_t i = 0; i < matches.gl_pathc; ++i) files.insert(fs::path(matches.gl_pathv[i]));
    }
    globfree(&matches);
    if (status != 0) throw InputError("--images: " + pattern + ": matches no file");
  }
  return {files.begin(), files.end()};
}

CheckerboardResult CalibrateCheckerboard(const CheckerboardOptions& options) {
  // A board has 2..kMaxBoardCorners inner corners per side.
  constexpr int kMaxBoardCorners = 1000;
  if (options.board_width < 2 || options.board_height < 2 ||
      options.board_width > kMaxBoardCorners || options.board_height > kMaxBoardCorners) {
    throw InputError("--board: expected 2x2 to " + std::to_string(kMaxBoardCorners) + "x" +
                     std::to_string(kMaxBoardCorners) + " inner corners, got " +
                     std::to_string(options.board_width) + "x" +
                     std::to_string(options.board_height));
  }
  if (!(options.square_size > 0) || !std::isfinite(options.square_size)) {
    throw InputError("--square: must be a finite number > 0");
  }
  if (options.distortion_terms != 4 && options.distortion_terms != 5 &&
      options.distortion_terms != 8) {
    throw InputError("--distortion-terms: expected 4, 5 or 8");
  }
  if (options.fix_aspect_ratio &&
      !(options.aspect_ratio > 0 && std::isfinite(options.aspect_ratio))) {
    throw InputError("--fix-aspect-ratio: must be a finite number > 0");
  }
  if (!(options.max_view_rms_px >= 0) || !std::isfinite(options.max_view_rms_px)) {
    throw InputError("--max-view-rms: must be a finite number >= 0");
  }
  limits::CheckRange(options.subpixel_window, 1, limits::kMaxImageSide, "--subpixel-window");
  if (options.images.empty()) throw InputError("--images: no images given");

  // Detect in parallel; each result goes to its own slot, so the outcome does
  // not depend on the thread count.
  std::vector<Detection> detections(options.images.size());
  cv::parallel_for_(cv::Range(0, static_cast<int>(options.images.size())),
                    [&](const cv::Range& range) {
                      for (int i = range.start; i < range.end; ++i)
                        detections[i] = DetectBoard(options.images[i], options);
                    });
  for (const Detection& d : detections) {
    if (!d.fatal.empty()) throw InputError(d.fatal);
  }

  CheckerboardResult result;
  std::vector<size_t> used;
  // The image size is that of the first image with a board.
  std::optional<cv::Size> size;
  for (const Detection& d : detections) {
    if (d.read && d.found) {
      size = d.size;
      break;
    }
  }
  for (size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    const fs::path& image = options.images[i];
    if (!d.read) {
      result.rejected.push_back({image, "cannot read: " + d.error});
    } else if (!d.found) {
      result.rejected.push_back({image, "no " + std::to_string(options.board_width) + "x" +
                                            std::to_string(options.board_height) + " board found"});
    } else if (d.size != *size) {
      result.rejected.push_back(
          {image, "size " + std::to_string(d.size.width) + "x" + std::to_string(d.size.height) +
                      " differs from " + std::to_string(size->width) + "x" +
                      std::to_string(size->height) + " of the first image with a board"});
    } else {
      used.push_back(i);
    }
  }
  const auto require_views = [&] {
    if (used.size() < 3) {
      std::string message = "checkerboard: need at least 3 views with a detected board, have " +
                            std::to_string(used.size());
      for (const auto& r : result.rejected)
        message += "; " + r.image.filename().string() + ": " + r.reason;
      throw InputError(message);
    }
  };
  require_views();

  const auto points_of = [&] {
    std::vector<std::vector<cv::Point2f>> points;
    for (size_t i : used) points.push_back(detections[i].corners);
    return points;
  };
  Calibration c = Calibrate(points_of(), *size, options);
  if (options.max_view_rms_px > 0) {
    std::vector<size_t> kept;
    for (size_t v = 0; v < used.size(); ++v) {
      if (c.view_rms[v] > options.max_view_rms_px) {
        result.rejected.push_back(
            {options.images[used[v]], "reprojection RMS " + Fixed(c.view_rms[v], 3) + " px > " +
                                          Fixed(options.max_view_rms_px, 3) + " px"});
      } else {
        kept.push_back(used[v]);
      }
    }
    if (kept.size() != used.size()) {
      used = kept;
      require_views();
      c = Calibrate(points_of(), *size, options);
    }
  }

  // Intrinsics.
  Camera& camera = result.camera;
  camera.width = size->width;
  camera.height = size->height;
  const cv::Mat& k = c.camera_matrix;
  camera.intrinsics.fx = k.at<double>(0, 0);
  camera.intrinsics.fy = k.at<double>(1, 1);
  camera.intrinsics.cx = k.at<double>(0, 2);
  camera.intrinsics.cy = k.at<double>(1, 2);
  camera.intrinsics.skew = k.at<double>(0, 1);
  const int terms = options.distortion_terms;
  for (int i = 0; i < terms; ++i)
    camera.intrinsics.distortion.push_back(c.distortion.at<double>(i));
  result.rms_px = c.rms;
  result.view_rms_px = c.view_rms;

  // Views in the board frame.
  std::set<std::string> ids;
  Sequence& sequence = result.sequence;
  sequence.kind = SequenceKind::kUnordered;
  for (size_t v = 0; v < used.size(); ++v) {
    View view;
    view.image = fs::absolute(options.images[used[v]]).lexically_normal();
    view.id = view.image.filename().string();
    if (!ids.insert(view.id).second) {
      view.id = view.image.string();
      ids.insert(view.id);
    }
    view.camera = camera;
    cv::Matx33d r;
    cv::Rodrigues(c.rvecs[v], r);
    Eigen::Matrix3d cam_from_board;
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) cam_from_board(a, b) = r(a, b);
    }
    const Eigen::Vector3d t(c.tvecs[v].at<double>(0), c.tvecs[v].at<double>(1),
                            c.tvecs[v].at<double>(2));
    Eigen::Isometry3d board_from_cam = Eigen::Isometry3d::Identity();
    board_from_cam.linear() = cam_from_board.transpose();
    board_from_cam.translation() = -cam_from_board.transpose() * t;
    // World z up: the board lies on z = 0 with the cameras above it.
    Eigen::Isometry3d world_from_board = Eigen::Isometry3d::Identity();
    world_from_board.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
    view.camera.world_from_cam = world_from_board * board_from_cam;
    sequence.views.push_back(std::move(view));
  }
  nlohmann::json rejected = nlohmann::json::array();
  for (const auto& r : result.rejected)
    rejected.push_back({{"image", r.image.string()}, {"reason", r.reason}});
  sequence.metadata["calibration"] = {
      {"method", "checkerboard"},
      {"board", {options.board_width, options.board_height}},
      {"square_size", options.square_size},
      {"rms_px", result.rms_px},
      {"view_rms_px", result.view_rms_px},
      {"fix_aspect_ratio", options.fix_aspect_ratio},
      {"distortion_terms", options.distortion_terms},
      {"rejected", rejected},
      {"world",
       "board on z = 0: inner corner (i,j) at (i, -j, 0) * square_size, cameras at z > 0"}};
  return result;
}

void WriteCalibration(const CheckerboardResult& result, const CheckerboardOptions& options,
                      const fs::path& output) {
  std::string extension = output.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(), ::tolower);
  if (extension == ".json") {
    SaveSequence(result.sequence, output);
  } else if (extension == ".yml" || extension == ".yaml" || extension == ".xml") {
    int flags = 0;
    if (options.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
    if (options.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
    if (options.fix_principal_point) flags |= cv::CALIB_FIX_PRINCIPAL_POINT;
    nlohmann::json extra = {{"nframes", static_cast<int>(result.sequence.views.size())},
                            {"board_width", options.board_width},
                            {"board_height", options.board_height},
                            {"square_size", options.square_size},
                            {"flags", flags},
                            {"avg_reprojection_error", result.rms_px},
                            {"per_view_reprojection_errors", result.view_rms_px}};
    if (options.fix_aspect_ratio) extra["aspectRatio"] = options.aspect_ratio;
    WriteOpenCvIntrinsics(output, result.camera, extra);
  } else {
    throw InputError(output.string() + ": unknown output format (use .json, .yml, .yaml or .xml)");
  }
}

std::string CalibrationReport(const CheckerboardResult& result) {
  std::ostringstream out;
  const Intrinsics& in = result.camera.intrinsics;
  out << "views used: " << result.sequence.views.size() << ", rejected: " << result.rejected.size()
      << "\n";
  out << "RMS reprojection error: " << Fixed(result.rms_px, 4) << " px\n";
  out << "image size: " << result.camera.width << "x" << result.camera.height << "\n";
  out << "fx " << Fixed(in.fx, 3) << "  fy " << Fixed(in.fy, 3) << "  cx " << Fixed(in.cx, 3)
      << "  cy " << Fixed(in.cy, 3) << "\n";
  out << "distortion (k1 k2 p1 p2 k3 ...):";
  for (double k : in.distortion) out << " " << std::setprecision(6) << k;
  out << "\n";
  for (size_t v = 0; v < result.sequence.views.size(); ++v) {
    out << "  " << result.sequence.views[v].id << ": " << Fixed(result.view_rms_px[v], 3)
        << " px\n";
  }
  for (const auto& r : result.rejected)
    out << "  rejected " << r.image.filename().string() << ": " << r.reason << "\n";
  return out.str();
}

}  // namespace rayspace::calib

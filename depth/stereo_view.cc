#include "depth/stereo_view.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "io/image_io.h"

namespace rayspace::depth {
namespace {

bool HasDistortion(const calib::Camera& camera) {
  return std::any_of(camera.intrinsics.distortion.begin(), camera.intrinsics.distortion.end(),
                     [](double k) { return k != 0; });
}

cv::Mat ToLuma(const cv::Mat& image) {
  cv::Mat grey;
  switch (image.channels()) {
    case 1:
      grey = image;
      break;
    case 2:
      cv::extractChannel(image, grey, 0);
      break;  // grey + alpha
    case 3:
      cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);
      break;
    default:
      cv::cvtColor(image, grey, cv::COLOR_RGBA2GRAY);
      break;
  }
  cv::Mat out;
  grey.convertTo(out, CV_32F);
  return out;
}

}  // namespace

Eigen::Matrix3d PinholeMatrix(const calib::Camera& camera) {
  const calib::Intrinsics& in = camera.intrinsics;
  Eigen::Matrix3d k;
  k << in.fx, in.skew, in.cx, 0, in.fy, in.cy, 0, 0, 1;
  return k;
}

calib::Camera ResampledPinhole(const calib::Camera& camera, double factor) {
  RAYSPACE_CHECK(factor > 0 && std::isfinite(factor), "factor " << factor);
  calib::Camera out = camera;
  out.width = std::max(1, static_cast<int>(std::lround(camera.width * factor)));
  out.height = std::max(1, static_cast<int>(std::lround(camera.height * factor)));
  const double sx = static_cast<double>(out.width) / camera.width;
  const double sy = static_cast<double>(out.height) / camera.height;
  calib::Intrinsics& in = out.intrinsics;
  in.fx *= sx;
  in.skew *= sx;
  in.cx = (in.cx + 0.5) * sx - 0.5;
  in.fy *= sy;
  in.cy = (in.cy + 0.5) * sy - 0.5;
  in.distortion.clear();
  return out;
}

std::vector<StereoView> PrepareStereoViews(const calib::View& view,
                                           const std::vector<double>& factors, double smoothing) {
  const cv::Mat image = io::ReadImage(view.image, io::PixelType::kFloat);
  if (image.cols != view.camera.width || image.rows != view.camera.height) {
    throw InputError(view.image.string() + ": image is " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + " but the camera is " +
                     std::to_string(view.camera.width) + "x" + std::to_string(view.camera.height));
  }
  cv::Mat grey = ToLuma(image);
  calib::Camera pinhole = view.camera;
  if (HasDistortion(view.camera)) {
    const calib::UndistortionMaps maps = calib::ComputeUndistortionMaps(view.camera);
    cv::Mat undistorted;
    cv::remap(grey, undistorted, maps.map_x, maps.map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    grey = undistorted;
    pinhole = maps.undistorted;
  }
  std::vector<StereoView> out;
  for (double factor : factors) {
    StereoView stereo;
    stereo.camera = ResampledPinhole(pinhole, factor);
    if (stereo.camera.width == grey.cols && stereo.camera.height == grey.rows) {
      stereo.grey = grey.clone();
    } else {
      cv::resize(grey, stereo.grey, cv::Size(stereo.camera.width, stereo.camera.height), 0, 0,
                 factor < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    }
    if (smoothing > 0) {
      cv::GaussianBlur(stereo.grey, stereo.grey, cv::Size(0, 0), smoothing);
    }
    out.push_back(std::move(stereo));
  }
  return out;
}

cv::Mat ToViewPixels(const cv::Mat& map, const StereoView& stereo, const calib::Camera& camera,
                     bool is_depth, double agreement) {
  RAYSPACE_CHECK(map.type() == CV_32FC1 && map.cols == stereo.camera.width &&
                 map.rows == stereo.camera.height);
  const bool distorted = HasDistortion(camera);
  if (!distorted && map.cols == camera.width && map.rows == camera.height) return map.clone();
  const calib::Intrinsics& in = camera.intrinsics;
  const calib::Intrinsics& st = stereo.camera.intrinsics;
  cv::Mat out(camera.height, camera.width, CV_32FC1, cv::Scalar(0));
  cv::parallel_for_(cv::Range(0, camera.height), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      float* o = out.ptr<float>(v);
      for (int u = 0; u < camera.width; ++u) {
        // The pixel's undistorted normalised coordinates, then its place in `stereo`.
        Eigen::Vector2d xy;
        if (distorted) {
          const std::optional<Eigen::Vector2d> n = calib::PixelToNormalized(in, {u, v});
          if (!n) continue;
          xy = *n;
        } else {
          const double y = (v - in.cy) / in.fy;
          xy = {(u - in.cx - in.skew * y) / in.fx, y};
        }
        const double sx = st.fx * xy.x() + st.skew * xy.y() + st.cx;
        const double sy = st.fy * xy.y() + st.cy;
        if (sx < -0.5 || sy < -0.5 || sx > map.cols - 0.5 || sy > map.rows - 0.5) continue;
        const int x0 = std::clamp(static_cast<int>(std::floor(sx)), 0, map.cols - 1);
        const int y0 = std::clamp(static_cast<int>(std::floor(sy)), 0, map.rows - 1);
        const int x1 = std::min(x0 + 1, map.cols - 1), y1 = std::min(y0 + 1, map.rows - 1);
        const float fx = static_cast<float>(std::clamp(sx - x0, 0.0, 1.0));
        const float fy = static_cast<float>(std::clamp(sy - y0, 0.0, 1.0));
        const float s[4] = {map.at<float>(y0, x0), map.at<float>(y0, x1), map.at<float>(y1, x0),
                            map.at<float>(y1, x1)};
        const float w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
        const int nearest = (fx < 0.5f ? 0 : 1) + (fy < 0.5f ? 0 : 2);
        if (!is_depth) {
          o[u] = w[0] * s[0] + w[1] * s[1] + w[2] * s[2] + w[3] * s[3];
          continue;
        }
        const float lo = std::min({s[0], s[1], s[2], s[3]});
        const float hi = std::max({s[0], s[1], s[2], s[3]});
        if (lo > 0 && hi <= lo * (1 + agreement)) {
          // Bilinear in inverse depth (linear in the image for a plane).
          float inverse = 0;
          for (int i = 0; i < 4; ++i) inverse += w[i] / s[i];
          o[u] = 1.0f / inverse;
        } else {
          o[u] = s[nearest];
        }
      }
    }
  });
  return out;
}

}  // namespace rayspace::depth

// Helpers shared by the scene tests.
#pragma once

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "calib/camera.h"
#include "tests/pinhole_camera.h"
#include "tests/temp_dir.h"

namespace rayspace::scene::testing {

using test_support::TempDir;

// A pinhole camera at `center` looking at `target` (world z up), square pixels,
// principal point at the image centre.
inline calib::Camera LookAtCamera(const Eigen::Vector3d& center, const Eigen::Vector3d& target,
                                  int width, int height, double horizontal_fov_deg,
                                  const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ()) {
  return test_support::PinholeCamera(
      width, height, calib::FocalFromHorizontalFov(width, horizontal_fov_deg * M_PI / 180.0),
      calib::LookAt(center, target - center, up));
}

// PSNR (dB) of two float images with values in [0, 1].
inline double Psnr(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  diff = diff.mul(diff);
  const cv::Scalar sum = cv::sum(diff);
  const double mse =
      (sum[0] + sum[1] + sum[2] + sum[3]) / (static_cast<double>(a.total()) * a.channels());
  return mse == 0 ? 1e9 : 10.0 * std::log10(1.0 / mse);
}

}  // namespace rayspace::scene::testing

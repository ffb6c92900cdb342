#include "depth/consistency.h"

#include <cmath>

#include <tbb/parallel_for.h>
#include <Eigen/Dense>

#include "base/error.h"
#include "depth/stereo_view.h"

namespace rayspace::depth {

ConsistentDepth CheckConsistency(int ref, const std::vector<calib::Camera>& cameras,
                                 const std::vector<cv::Mat>& depths,
                                 const std::vector<int>& neighbours,
                                 const ConsistencyOptions& options) {
  RAYSPACE_CHECK(cameras.size() == depths.size() && ref >= 0 &&
                 ref < static_cast<int>(cameras.size()));
  const cv::Mat& depth = depths[ref];
  const int width = depth.cols, height = depth.rows;
  ConsistentDepth out;
  out.depth = cv::Mat(height, width, CV_32FC1, cv::Scalar(0));
  out.confidence = cv::Mat(height, width, CV_32FC1, cv::Scalar(0));
  if (neighbours.empty()) return out;
  struct Judge {
    Eigen::Matrix3d rotation;     // K_n R K_r^-1
    Eigen::Vector3d translation;  // K_n t
    const cv::Mat* depth;
  };
  std::vector<Judge> judges;
  const Eigen::Matrix3d k_ref_inv = PinholeMatrix(cameras[ref]).inverse();
  for (int j : neighbours) {
    const Eigen::Isometry3d n_from_r =
        cameras[j].world_from_cam.inverse() * cameras[ref].world_from_cam;
    const Eigen::Matrix3d k = PinholeMatrix(cameras[j]);
    judges.push_back({k * n_from_r.linear() * k_ref_inv, k * n_from_r.translation(), &depths[j]});
  }
  const float share = 1.0f / static_cast<float>(neighbours.size());
  tbb::parallel_for(0, height, [&](int y) {
    const float* z_row = depth.ptr<float>(y);
    float* out_depth = out.depth.ptr<float>(y);
    float* out_confidence = out.confidence.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      const double z = z_row[x];
      if (!(z > 0)) continue;
      int confirming = 0;
      for (const Judge& judge : judges) {
        // K_n X_n = z K_n R K_r^-1 p + K_n t; its third coordinate is z_n.
        const Eigen::Vector3d q =
            z * (judge.rotation * Eigen::Vector3d(x, y, 1)) + judge.translation;
        if (!(q.z() > 0)) continue;
        const int u = static_cast<int>(std::lround(q.x() / q.z()));
        const int v = static_cast<int>(std::lround(q.y() / q.z()));
        if (u < 0 || v < 0 || u >= judge.depth->cols || v >= judge.depth->rows) continue;
        const double z_n = judge.depth->ptr<float>(v)[u];
        if (z_n > 0 && std::abs(z_n - q.z()) <= options.tolerance * q.z()) ++confirming;
      }
      if (confirming >= options.min_confirming) {
        out_depth[x] = static_cast<float>(z);
        out_confidence[x] = confirming * share;
      }
    }
  });
  return out;
}

}  // namespace rayspace::depth

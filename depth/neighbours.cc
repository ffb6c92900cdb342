#include "depth/neighbours.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "depth/depth_range.h"

namespace rayspace::depth {
namespace {

double Baseline(const calib::Camera& a, const calib::Camera& b) {
  return (calib::CameraCenter(a) - calib::CameraCenter(b)).norm();
}

double AngleWeight(double angle_deg) {
  if (angle_deg < 0.5) return 0;
  if (angle_deg < 3) return angle_deg / 3;
  if (angle_deg <= 30) return 1;
  return std::max(0.0, (60 - angle_deg) / 30);
}

}  // namespace

std::vector<int> CandidateNeighbours(const std::vector<calib::Camera>& cameras, int ref,
                                     int count) {
  std::vector<std::pair<double, int>> by_baseline;
  for (int j = 0; j < static_cast<int>(cameras.size()); ++j) {
    if (j == ref) continue;
    by_baseline.emplace_back(Baseline(cameras[ref], cameras[j]), j);
  }
  std::sort(by_baseline.begin(), by_baseline.end());
  std::vector<int> out;
  for (const auto& [baseline, j] : by_baseline) {
    if (static_cast<int>(out.size()) >= count) break;
    if (SharedFrustum(cameras[ref], cameras[j])) out.push_back(j);
  }
  return out;
}

std::vector<Neighbour> SelectNeighbours(const std::vector<calib::Camera>& cameras, int ref,
                                        const std::vector<Eigen::Vector3d>& points_in_world,
                                        int count) {
  const Eigen::Vector3d ref_center = calib::CameraCenter(cameras[ref]);
  std::vector<std::pair<double, Neighbour>> scored;  // (baseline, neighbour)
  for (int j = 0; j < static_cast<int>(cameras.size()); ++j) {
    if (j == ref || points_in_world.empty()) continue;
    const Eigen::Vector3d center = calib::CameraCenter(cameras[j]);
    std::vector<double> angles;
    for (const Eigen::Vector3d& point : points_in_world) {
      if (!calib::WorldToPixel(cameras[j], point)) continue;
      const Eigen::Vector3d a = (point - ref_center).normalized();
      const Eigen::Vector3d b = (point - center).normalized();
      angles.push_back(std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / std::numbers::pi);
    }
    Neighbour n;
    n.view = j;
    n.overlap = static_cast<double>(angles.size()) / static_cast<double>(points_in_world.size());
    if (n.overlap < kMinOverlap) continue;
    std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
    n.angle_deg = angles[angles.size() / 2];
    n.score = n.overlap * AngleWeight(n.angle_deg);
    if (n.score <= 0) continue;
    scored.emplace_back(Baseline(cameras[ref], cameras[j]), n);
  }
  std::sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) {
    if (a.second.score != b.second.score) return a.second.score > b.second.score;
    if (a.first != b.first) return a.first < b.first;
    return a.second.view < b.second.view;
  });
  std::vector<Neighbour> out;
  for (const auto& [baseline, n] : scored) {
    if (static_cast<int>(out.size()) >= count) break;
    out.push_back(n);
  }
  return out;
}

}  // namespace rayspace::depth

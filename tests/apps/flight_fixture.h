// A flight over flat textured ground in any world orientation, written to disk
// as a sequence (images + views.json) with the analytic colour of every ray, for
// tests of render jobs and layout generators against an exact truth.
#pragma once

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "apps/render_job.h"
#include "base/error.h"
#include "calib/camera.h"
#include "calib/sequence.h"
#include "io/image_io.h"
#include "tests/pinhole_camera.h"

namespace rayspace::apps::testing {

namespace fs = std::filesystem;

inline fs::path TempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("rayspace_apps_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Expects `call` to throw an InputError whose one-line message contains `part`.
inline void ExpectError(const std::function<void()>& call, const std::string& part) {
  try {
    call();
    ADD_FAILURE() << "no error, expected one containing \"" << part << "\"";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find(part), std::string::npos) << error.what();
    EXPECT_EQ(std::string(error.what()).find('\n'), std::string::npos) << error.what();
  }
}

inline constexpr int kWidth = 96, kHeight = 72;
inline constexpr double kAltitude = 40, kFocal = 60;

// Smooth colour of the ground at in-plane coordinates (a, b).
inline Eigen::Vector3f GroundColor(double a, double b) {
  return {static_cast<float>(0.5 + 0.35 * std::sin(0.45 * a + 0.1 * b)),
          static_cast<float>(0.5 + 0.35 * std::cos(0.35 * b - 0.2 * a)),
          static_cast<float>(0.5 + 0.25 * std::sin(0.3 * (a + b)))};
}

// World "up" and the two ground axes for each convention; the whole scene
// (ground, cameras) scaled by `scale` and moved by `offset` (stability at the
// extremes: the same flight in micrometres or megametres, far from the origin).
struct World {
  Eigen::Vector3d up, a, b;
  double scale = 1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};
inline World ZUp() {
  return {Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()};
}
inline World YUp() {
  return {Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitZ()};
}

// The ground (through world.offset, normal `up`) seen by `ray`: colour, or none.
inline std::optional<Eigen::Vector3f> Trace(const World& world, const Eigen::Vector3d& origin,
                                            const Eigen::Vector3d& direction) {
  const double along = direction.dot(world.up);
  if (!(along < 0)) return std::nullopt;
  const double t = (world.offset - origin).dot(world.up) / along;
  if (!(t > 0)) return std::nullopt;
  const Eigen::Vector3d p = (origin + t * direction - world.offset) / world.scale;
  return GroundColor(p.dot(world.a), p.dot(world.b));
}

// Views at ground coordinate a = xs looking down (image x = a, image y = -b; with
// `along_image_y`, image x = b and image y = a: the flight runs down the images).
// The principal point is the image's middle moved by `principal_offset` pixels.
inline fs::path WriteFlight(const fs::path& dir, const World& world, const std::vector<double>& xs,
                            bool along_image_y = false, double principal_offset = 0) {
  fs::create_directories(dir / "images");
  calib::Sequence sequence;
  sequence.kind = calib::SequenceKind::kFlightPath;
  for (size_t i = 0; i < xs.size(); ++i) {
    calib::View view;
    char id[32];
    std::snprintf(id, sizeof(id), "%04zu", i);
    view.id = id;
    Eigen::Matrix3d axes;
    axes.col(0) = along_image_y ? world.b : world.a;
    axes.col(1) = along_image_y ? world.a : -world.b;
    axes.col(2) = -world.up;
    calib::Camera& camera = view.camera;
    camera = test_support::PinholeCamera(
        kWidth, kHeight, kFocal,
        test_support::CameraPose(
            axes, world.offset + world.scale * (xs[i] * world.a + kAltitude * world.up)));
    camera.intrinsics.cx += principal_offset;
    camera.intrinsics.cy += principal_offset;
    cv::Mat rgb(kHeight, kWidth, CV_32FC3);
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        const glc::Ray ray = calib::PixelToRay(camera, Eigen::Vector2d(x, y));
        const Eigen::Vector3f c = Trace(world, ray.origin, ray.direction).value();
        rgb.at<cv::Vec3f>(y, x) = cv::Vec3f(c.x(), c.y(), c.z());
      }
    }
    view.image = dir / "images" / (view.id + ".png");
    io::WriteImage(view.image, rgb, io::PixelType::kUint8);
    sequence.views.push_back(view);
  }
  calib::SaveSequence(sequence, dir / "views.json");
  return dir / "views.json";
}

// dir/layout.json: a 120 x 60 pushbroom from view 0000 to `to_view` over the flight
// (every pixel goes through the light field), 8 px cells, with the given "radiance".
inline fs::path WritePushbroomLayout(const fs::path& dir, const std::string& radiance,
                                     const std::string& to_view = "0002") {
  const fs::path file = dir / "layout.json";
  std::ofstream(file) << R"({"version": 1, "sequence": "views.json",
    "output": {"width": 120, "height": 60}, "mesh": {"cell_px": 8},
    "radiance": )" << radiance
                      << R"(,
    "fragments": [{"source": {"pushbroom": {"from_view": "0000", "to_view": ")"
                      << to_view << R"(", "size": [120, 60]}}}]})";
  return file;
}

// Renders `layout` (rays exported) and measures it against the analytic ground.
struct Measured {
  double covered = 0;  // share of pixels with alpha > 0.99
  double psnr_db = 0;  // covered pixels against the traced rays
  RenderJobResult result;
  int64_t wrong_rays = 0;  // covered pixels whose ray misses the ground
};

inline Measured RenderAndMeasure(const fs::path& dir, const World& world, const fs::path& layout) {
  RenderJob job;
  job.layout = layout;
  job.output = dir / "out.png";
  job.export_rays = dir / "rays.exr";
  job.quiet = true;
  Measured m;
  m.result = RunRenderJob(job);
  const cv::Mat rgba = io::ReadImage(dir / "out.png");
  const cv::Mat rays = io::ReadImageChannels(dir / "rays.exr", render::kRayChannelNames);
  int64_t covered = 0;
  double squared = 0;
  for (int y = 0; y < rgba.rows; ++y) {
    for (int x = 0; x < rgba.cols; ++x) {
      const cv::Vec4f p = rgba.at<cv::Vec4f>(y, x);
      if (!(p[3] > 0.99f)) continue;
      ++covered;
      const float* r = rays.ptr<float>(y) + 6 * x;
      const auto truth =
          Trace(world, Eigen::Vector3d(r[0], r[1], r[2]), Eigen::Vector3d(r[3], r[4], r[5]));
      if (!truth) {
        ++m.wrong_rays;
        continue;
      }
      for (int c = 0; c < 3; ++c) squared += std::pow(p[c] - (*truth)(c), 2);
    }
  }
  m.covered = static_cast<double>(covered) / (rgba.rows * rgba.cols);
  m.psnr_db = covered > 0 ? 10 * std::log10(1.0 / (squared / (3.0 * covered))) : 0;
  return m;
}

}  // namespace rayspace::apps::testing

// Small in-memory stand-ins for the mosaic tests: a textured ground plane as a
// RadianceSource, source-view images rendered from it as a ViewSampler, and
// nadir cameras over it.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "calib/camera.h"
#include "calib/sequence.h"
#include "mosaic/layout.h"
#include "render/source_image.h"
#include "scene/radiance.h"
#include "tests/pinhole_camera.h"

namespace rayspace::mosaic::testing {

// A GLC fragment of size w x h with generators at three of its corners (pixels
// (0, 0), (w - 1, 0), (0, h - 1)).
inline FragmentSpec GlcFragment(const std::string& name, int w, int h,
                                const std::array<Eigen::Vector3d, 3>& origins,
                                const std::array<Eigen::Vector3d, 3>& directions) {
  FragmentSpec f;
  f.name = name;
  f.kind = FragmentKind::kGlc;
  f.width = w;
  f.height = h;
  const std::array<Eigen::Vector2d, 3> pixels = {Eigen::Vector2d(0, 0), Eigen::Vector2d(w - 1, 0),
                                                 Eigen::Vector2d(0, h - 1)};
  for (int i = 0; i < 3; ++i) f.generators[i] = {pixels[i], origins[i], directions[i]};
  return f;
}

// Smooth colour on the world plane z = 0 (periods of tens of pixels at the
// test cameras' scale, so bilinear resampling error stays small).
inline Eigen::Vector3f GroundColor(double x, double y) {
  return {static_cast<float>(0.5 + 0.4 * std::sin(0.7 * x + 0.2 * y)),
          static_cast<float>(0.5 + 0.4 * std::cos(0.5 * y - 0.3 * x)),
          static_cast<float>(0.5 + 0.3 * std::sin(0.4 * (x + y)))};
}

class GroundPlane : public scene::RadianceSource {
 public:
  void Sample(std::span<const glc::Ray> rays, std::span<scene::RaySample> out) const override {
    for (size_t i = 0; i < rays.size(); ++i) {
      const glc::Ray& ray = rays[i];
      out[i] = {};
      if (ray.direction.z() >= 0 || ray.origin.z() <= 0) continue;
      const double t = -ray.origin.z() / ray.direction.z();
      const Eigen::Vector3d hit = ray.origin + t * ray.direction;
      out[i].rgb = GroundColor(hit.x(), hit.y());
      out[i].alpha = 1;
      out[i].depth = static_cast<float>(t);
    }
  }
};

// Camera at `center` looking straight down: image x = world +x, image y = world -y.
inline calib::Camera NadirCamera(const Eigen::Vector3d& center, int width, int height,
                                 double focal_px) {
  return test_support::PinholeCamera(
      width, height, focal_px,
      test_support::CameraPose(Eigen::Vector3d(1, -1, -1).asDiagonal(), center));
}

inline calib::Sequence MakeSequence(const std::vector<calib::Camera>& cameras) {
  calib::Sequence sequence;
  sequence.kind = calib::SequenceKind::kFlightPath;
  for (size_t i = 0; i < cameras.size(); ++i) {
    calib::View view;
    char id[32];
    std::snprintf(id, sizeof(id), "%04zu", i);
    view.id = id;
    view.camera = cameras[i];
    view.image = "/nonexistent/" + view.id + ".png";
    sequence.views.push_back(view);
  }
  return sequence;
}

// The views' images rendered from a source (point samples at pixel centres,
// stored as 8-bit RGB like decoded files) and bilinear lookups into them with
// the LightField's rules: PinViewImage hands out the 8-bit image (the tiler's
// fast copy path), SampleView is SampleRgb8(kernel) over it (bilinear unless
// `kernel` is set) with alpha 0 outside [-0.5, size - 0.5].
class ImageViews : public render::ViewSampler {
 public:
  ImageViews(const scene::RadianceSource& source, const calib::Sequence& sequence) {
    for (const auto& view : sequence.views) {
      const calib::Camera& camera = view.camera;
      std::vector<glc::Ray> rays;
      for (int y = 0; y < camera.height; ++y) {
        for (int x = 0; x < camera.width; ++x) {
          rays.push_back(calib::PixelToRay(camera, Eigen::Vector2d(x, y)));
        }
      }
      std::vector<scene::RaySample> samples(rays.size());
      source.Sample(rays, samples);
      auto image = std::make_shared<cv::Mat>(camera.height, camera.width, CV_8UC3);
      for (int y = 0; y < camera.height; ++y) {
        for (int x = 0; x < camera.width; ++x) {
          const auto& rgb = samples[static_cast<size_t>(y) * camera.width + x].rgb;
          cv::Vec3b& out = image->at<cv::Vec3b>(y, x);
          for (int c = 0; c < 3; ++c) {
            out[c] = static_cast<uint8_t>(std::lround(std::clamp(rgb[c], 0.0f, 1.0f) * 255));
          }
        }
      }
      images_.push_back(image);
    }
  }
  scene::Interpolation kernel = scene::Interpolation::kBilinear;  // SampleView's and the pins'

  // View i's image (CV_8UC3, RGB order).
  const cv::Mat& image(size_t i) const { return *images_.at(i); }

  void SampleView(size_t view_index, std::span<const Eigen::Vector2d> pixels,
                  std::span<scene::RaySample> out) const override {
    const cv::Mat& image = *images_.at(view_index);
    for (size_t i = 0; i < pixels.size(); ++i) {
      out[i] = {};
      const double x = pixels[i].x(), y = pixels[i].y();
      if (!(x >= -0.5 && y >= -0.5 && x <= image.cols - 0.5 && y <= image.rows - 0.5)) continue;
      out[i].rgb = render::SampleRgb8(kernel, image.ptr<uint8_t>(), image.cols, image.rows, x, y);
      out[i].alpha = 1;
    }
  }

  std::optional<render::PinnedViewImage> PinViewImage(size_t view_index) const override {
    const std::shared_ptr<const cv::Mat>& image = images_.at(view_index);
    render::PinnedViewImage pinned;
    pinned.hold = image;
    pinned.rgb = image->ptr<uint8_t>();
    pinned.width = image->cols;
    pinned.height = image->rows;
    pinned.kernel = kernel;
    return pinned;
  }

 private:
  std::vector<std::shared_ptr<const cv::Mat>> images_;
};

}  // namespace rayspace::mosaic::testing

// Pinhole renders of a RadianceSource (render_view.h).
#include "scene/render_view.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <vector>

#include "base/error.h"

namespace rayspace::scene {

void SampleParallel(const RadianceSource& source, std::span<const glc::Ray> rays,
                    std::span<RaySample> out) {
  RAYSPACE_CHECK(rays.size() == out.size());
  // simple_partitioner with grain kSampleBatch: every chunk is exactly one batch
  // [k * kSampleBatch, (k + 1) * kSampleBatch), whatever the thread count.
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, rays.size(), kSampleBatch),
      [&](const tbb::blocked_range<size_t>& range) {
        for (size_t begin = range.begin(); begin < range.end(); begin += kSampleBatch) {
          const size_t count = std::min(kSampleBatch, range.end() - begin);
          source.Sample(rays.subspan(begin, count), out.subspan(begin, count));
        }
      },
      tbb::simple_partitioner());
}

ViewRender RenderView(const RadianceSource& source, const calib::Camera& camera,
                      const ViewRenderOptions& options) {
  const int n = options.supersampling;
  if (n < 1 || n > 16) {
    throw InputError("supersampling: expected 1 to 16 samples per axis, got " + std::to_string(n));
  }
  if (camera.width <= 0 || camera.height <= 0) {
    throw InputError("camera: expected a positive image size, got " + std::to_string(camera.width) +
                     "x" + std::to_string(camera.height));
  }
  const int width = camera.width, height = camera.height;
  ViewRender render;
  render.rgb.create(height, width, CV_32FC3);
  render.depth.create(height, width, CV_32FC1);
  render.alpha.create(height, width, CV_32FC1);
  const Eigen::Vector3d axis = calib::OpticalAxis(camera);
  // Odd n: the middle subsample is the pixel centre and gives the depth; even n:
  // one extra centre ray per pixel.
  const bool extra_centre = n % 2 == 0;
  const int per_pixel = n * n + (extra_centre ? 1 : 0);
  const int centre_index = extra_centre ? n * n : (n / 2) * n + n / 2;
  const double inv_samples = 1.0 / (n * n);

  // One row per task; rows are independent and each is summed in a fixed order,
  // so the bytes do not depend on the thread count.
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& rows) {
    std::vector<glc::Ray> rays(static_cast<size_t>(width) * per_pixel);
    std::vector<RaySample> samples(rays.size());
    for (int y = rows.begin(); y < rows.end(); ++y) {
      for (int x = 0; x < width; ++x) {
        glc::Ray* pixel_rays = &rays[static_cast<size_t>(x) * per_pixel];
        for (int k = 0; k < per_pixel; ++k) {
          Eigen::Vector2d pixel(x, y);
          if (k < n * n)
            pixel += Eigen::Vector2d(((k % n) + 0.5) / n - 0.5, ((k / n) + 0.5) / n - 0.5);
          // Outside the invertible distortion region: a zero direction = a miss.
          const auto ray = calib::TryPixelToRay(camera, pixel);
          pixel_rays[k] =
              ray ? *ray : glc::Ray{calib::CameraCenter(camera), Eigen::Vector3d::Zero()};
        }
      }
      source.Sample(rays, samples);
      auto* rgb_row = render.rgb.ptr<cv::Vec3f>(y);
      auto* depth_row = render.depth.ptr<float>(y);
      auto* alpha_row = render.alpha.ptr<float>(y);
      for (int x = 0; x < width; ++x) {
        const RaySample* s = &samples[static_cast<size_t>(x) * per_pixel];
        Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
        double alpha = 0;
        for (int k = 0; k < n * n; ++k) {
          rgb += s[k].rgb.cast<double>();
          alpha += s[k].alpha;
        }
        rgb *= inv_samples;
        rgb_row[x] = cv::Vec3f(static_cast<float>(rgb.x()), static_cast<float>(rgb.y()),
                               static_cast<float>(rgb.z()));
        alpha_row[x] = static_cast<float>(alpha * inv_samples);
        const RaySample& centre = s[centre_index];
        const glc::Ray& centre_ray = rays[static_cast<size_t>(x) * per_pixel + centre_index];
        depth_row[x] = centre.alpha > 0
                           ? static_cast<float>(centre.depth * centre_ray.direction.dot(axis))
                           : 0.0f;
      }
    }
  });
  return render;
}

}  // namespace rayspace::scene

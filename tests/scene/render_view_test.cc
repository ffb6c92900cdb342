// Pinhole renders: depth maps against geometry, a textured plane against the
// analytic homography warp of its texture, coverage, determinism.
#include "scene/render_view.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <iostream>

#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "scene/mesh_builder.h"
#include "scene/scene.h"
#include "scene_test_util.h"
#include "tests/pinhole_camera.h"

namespace rayspace::scene {
namespace {

using testing::LookAtCamera;

SceneDescription Plane(double half, Material material) {
  SceneDescription d;
  d.materials.push_back(std::move(material));
  Mesh mesh;
  internal::AddQuad(mesh, {-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0},
                    {-half, -half}, {half, -half}, {half, half}, {-half, half});
  d.meshes.push_back(mesh);
  return d;
}

// z-depth of the ground plane z = 0 seen from `camera`, computed from the
// camera model alone: the ray through (x, y) has camera-frame direction
// (xn, yn, 1), so its z-depth is the altitude over the world z drop per unit of
// camera z: depth = h / -(R (xn, yn, 1))_z; for the optical axis at angle theta
// from the nadir this is the "altitude / cos(theta)" of the centre pixel.
double GroundDepth(const calib::Camera& camera, double x, double y) {
  const Eigen::Vector3d d_cam((x - camera.intrinsics.cx) / camera.intrinsics.fx,
                              (y - camera.intrinsics.cy) / camera.intrinsics.fy, 1);
  const Eigen::Vector3d d_world = camera.world_from_cam.linear() * d_cam;
  return camera.world_from_cam.translation().z() / -d_world.z();
}

TEST(RenderViewTest, GroundDepthIsAltitudeOverCosine) {
  Material m;
  m.pattern = Pattern::kChecker;
  const Scene scene(Plane(1000, m));
  const double altitude = 80;
  for (const double tilt_deg : {0.0, 20.0, 40.0}) {
    const double tilt = tilt_deg * M_PI / 180;
    const Eigen::Vector3d center(5, -7, altitude);
    // Looking down, tilted towards +y; "up" = +y keeps LookAt defined at nadir.
    const Eigen::Vector3d target = center + Eigen::Vector3d(0, std::sin(tilt), -std::cos(tilt));
    const calib::Camera camera =
        LookAtCamera(center, target, 64, 48, 60, Eigen::Vector3d(0, 1, 0.001));
    const ViewRender render = RenderView(scene, camera, {1});
    // Centre of the optical axis: altitude / cos(tilt) (interpolate the four
    // central pixels' analytic values would be circular; use the formula).
    EXPECT_NEAR(GroundDepth(camera, camera.intrinsics.cx, camera.intrinsics.cy),
                altitude / std::cos(tilt), 1e-9);
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        const double expected = GroundDepth(camera, x, y);
        // Float depth maps: relative 1e-6.
        ASSERT_NEAR(render.depth.at<float>(y, x), expected, 2e-6 * expected) << x << "," << y;
        ASSERT_EQ(render.alpha.at<float>(y, x), 1.0f);
      }
    }
    if (tilt_deg == 0.0) {  // fronto-parallel: z-depth is the altitude everywhere
      double lo, hi;
      cv::minMaxLoc(render.depth, &lo, &hi);
      EXPECT_NEAR(lo, altitude, 1e-4);
      EXPECT_NEAR(hi, altitude, 1e-4);
    }
  }
}

TEST(RenderViewTest, DistortedCameraDepthFollowsTheUndistortedRays) {
  Material m;
  const Scene scene(Plane(1000, m));
  calib::Camera camera = LookAtCamera({0, 0, 50}, {0, 30, 0}, 48, 32, 70);
  camera.intrinsics.distortion = {-0.2, 0.05, 0.001, -0.002, 0.0};
  const ViewRender render = RenderView(scene, camera, {1});
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const auto xy = calib::PixelToNormalized(camera.intrinsics, Eigen::Vector2d(x, y));
      ASSERT_TRUE(xy.has_value());
      const Eigen::Vector3d d_world =
          camera.world_from_cam.linear() * Eigen::Vector3d(xy->x(), xy->y(), 1);
      const double expected = 50 / -d_world.z();
      ASSERT_NEAR(render.depth.at<float>(y, x), expected, 2e-6 * expected) << x << "," << y;
    }
  }
  // Distortion matters here: the corner pixel's depth differs from the pinhole one.
  EXPECT_GT(std::abs(render.depth.at<float>(0, 0) - GroundDepth(camera, 0, 0)), 0.1);
}

TEST(RenderViewTest, DepthOfBoxRoofAndMissesAreZero) {
  SceneDescription d;
  d.materials.push_back(Material{});
  Mesh walls;
  internal::AddBox(walls, nullptr, {-10, -10, 0}, {10, 10, 25});
  d.meshes.push_back(walls);
  const Scene scene(std::move(d));
  // Nadir camera 100 m up: the roof (z = 25) is at depth 75; around it, nothing.
  const calib::Camera camera = LookAtCamera({0, 0, 100}, {0, 0, 0}, 40, 40, 40, {0, 1, 0});
  const ViewRender render = RenderView(scene, camera, {3});
  // Roof half-width 10 m at 75 m: tan = 0.133; image half-width tan(20deg) = 0.364.
  const double f = camera.intrinsics.fx;
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 40; ++x) {
      const double xn = std::abs(x - camera.intrinsics.cx) / f;
      const double yn = std::abs(y - camera.intrinsics.cy) / f;
      const float depth = render.depth.at<float>(y, x);
      if (xn < 10.0 / 75 * 0.97 && yn < 10.0 / 75 * 0.97) {
        EXPECT_NEAR(depth, 75.0f, 1e-4f);
      } else if (xn > 10.0 / 75 * 1.03 || yn > 10.0 / 75 * 1.03) {
        // Outside the roof, pixel centres see either a wall (x or y beyond the
        // roof edge at 75 m but within it at 100 m) or nothing.
        if (xn > 10.0 / 100 * 1.03 || yn > 10.0 / 100 * 1.03) {
          EXPECT_EQ(depth, 0.0f);
          EXPECT_EQ(render.alpha.at<float>(y, x), 0.0f);
        } else {
          EXPECT_GT(depth, 75.0f);
          EXPECT_LT(depth, 100.0f);
        }
      }
    }
  }
}

// The textured plane test: a texture on the plane z = 0 seen by a tilted
// pinhole is the texture warped by the homography H = K [r1 r2 t] A, where A
// maps texel coordinates to plane coordinates. Both sides sample the texture
// bilinearly at the same points, so they agree up to OpenCV's 1/32-pixel
// fixed-point interpolation weights.
TEST(RenderViewTest, TexturedPlaneMatchesHomographyWarp) {
  // A texture with sharp edges, stripes and glyphs (the hard case for resampling).
  const int tw = 256, th = 192;
  cv::Mat texture(th, tw, CV_32FC3);
  Material glyphs;
  glyphs.pattern = Pattern::kGlyphs;
  glyphs.period = 12;
  glyphs.base_rgb = {0.9f, 0.85f, 0.7f};
  glyphs.accent_rgb = {0.1f, 0.1f, 0.4f};
  for (int j = 0; j < th; ++j) {
    for (int i = 0; i < tw; ++i) {
      Eigen::Vector3f c = EvaluateAlbedo(glyphs, Eigen::Vector2d(i, -j));
      if (i % 32 < 3) c = {0.8f, 0.1f, 0.1f};  // stripes
      texture.at<cv::Vec3f>(j, i) = cv::Vec3f(c.x(), c.y(), c.z());
    }
  }
  const double plane_w = 8, plane_h = 6;  // metres, the quad [0, 8] x [0, 6]
  Material material;
  material.pattern = Pattern::kImage;
  material.image = std::make_shared<const cv::Mat>(texture);
  material.lit = false;
  SceneDescription d;
  d.materials.push_back(material);
  Mesh mesh;
  internal::AddQuad(mesh, {0, 0, 0}, {plane_w, 0, 0}, {plane_w, plane_h, 0}, {0, plane_h, 0},
                    {0, 0}, {1, 0}, {1, 1}, {0, 1});
  d.meshes.push_back(mesh);
  const Scene scene(std::move(d));

  // Oblique view of the plane's middle, entirely inside the quad.
  const calib::Camera camera = LookAtCamera({3.6, 2.4, 5.0}, {4.4, 3.5, 0}, 160, 120, 40);
  const ViewRender render = RenderView(scene, camera, {1});
  ASSERT_EQ(cv::countNonZero(render.alpha < 1.0f), 0) << "the view must lie inside the plane";

  // Texel (i, j) centre <-> uv ((i + 0.5) / tw, 1 - (j + 0.5) / th) <-> plane (u w, v h).
  Eigen::Matrix3d plane_from_texel;
  plane_from_texel << plane_w / tw, 0, 0.5 * plane_w / tw,  //
      0, -plane_h / th, plane_h - 0.5 * plane_h / th,       //
      0, 0, 1;
  const Eigen::Isometry3d cam_from_world = camera.world_from_cam.inverse();
  Eigen::Matrix3d rt;
  rt.col(0) = cam_from_world.linear().col(0);
  rt.col(1) = cam_from_world.linear().col(1);
  rt.col(2) = cam_from_world.translation();
  Eigen::Matrix3d k;
  k << camera.intrinsics.fx, 0, camera.intrinsics.cx, 0, camera.intrinsics.fy, camera.intrinsics.cy,
      0, 0, 1;
  const Eigen::Matrix3d image_from_texel = k * rt * plane_from_texel;
  cv::Matx33d h;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) h(r, c) = image_from_texel(r, c);
  }
  cv::Mat warped;
  cv::warpPerspective(texture, warped, h, cv::Size(camera.width, camera.height), cv::INTER_LINEAR,
                      cv::BORDER_WRAP);
  const double psnr = testing::Psnr(render.rgb, warped);
  // Measured ~50 dB; the bound leaves room for OpenCV's fixed-point weights but
  // fails for any half-pixel shift (~25 dB) or a wrong texel convention.
  RecordProperty("psnr_db", std::to_string(psnr));
  std::cerr << "textured plane vs homography warp: PSNR " << psnr << " dB\n";
  EXPECT_GT(psnr, 40.0);
  // Sanity: a half-pixel shift is clearly worse, so the test can fail.
  cv::Matx33d shift(1, 0, 0.5, 0, 1, 0, 0, 0, 1);
  cv::Mat shifted;
  cv::warpPerspective(texture, shifted, shift * h, cv::Size(camera.width, camera.height),
                      cv::INTER_LINEAR, cv::BORDER_WRAP);
  EXPECT_LT(testing::Psnr(render.rgb, shifted), psnr - 8);
}

TEST(RenderViewTest, SupersamplingGivesFractionalCoverageAtAnEdge) {
  // A plane covering x >= 0 only; a nadir camera whose pixel column 10 has its
  // centre exactly on the edge x = 0: with 2x2 samples half of them hit.
  SceneDescription d;
  d.materials.push_back(Material{});
  Mesh mesh;
  internal::AddQuad(mesh, {0, -100, 0}, {100, -100, 0}, {100, 100, 0}, {0, 100, 0}, {0, 0}, {1, 0},
                    {1, 1}, {0, 1});
  d.meshes.push_back(mesh);
  const Scene scene(std::move(d));
  // Camera x = world x, camera y = world -y, camera z = world -z (looking down).
  const calib::Camera camera = test_support::PinholeCamera(
      21, 5, 100,
      test_support::CameraPose(Eigen::Vector3d(1, -1, -1).asDiagonal(), Eigen::Vector3d(0, 0, 10)));
  for (const int n : {2, 4}) {
    const ViewRender render = RenderView(scene, camera, {n});
    for (int y = 0; y < camera.height; ++y) {
      EXPECT_EQ(render.alpha.at<float>(y, 9), 0.0f);
      EXPECT_EQ(render.alpha.at<float>(y, 10), 0.5f) << n;
      EXPECT_EQ(render.alpha.at<float>(y, 11), 1.0f);
      EXPECT_FLOAT_EQ(render.depth.at<float>(y, 11), 10.0f);
    }
  }
  EXPECT_THROW(RenderView(scene, camera, {0}), InputError);
  EXPECT_THROW(RenderView(scene, camera, {17}), InputError);
}

cv::Mat RenderCityWithThreads(int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const auto city = MakeBuiltinScene("city", 5);
  const calib::Camera camera = LookAtCamera({-60, -70, 90}, {10, 0, 0}, 160, 120, 60);
  const ViewRender render = RenderView(*city, camera, {2});
  cv::Mat both;
  cv::merge(std::vector<cv::Mat>{render.rgb, render.depth, render.alpha}, both);
  return both;
}

TEST(RenderViewTest, BytewiseEqualForOneAndTwoThreads) {
  const cv::Mat one = RenderCityWithThreads(1);
  const cv::Mat two = RenderCityWithThreads(2);
  ASSERT_EQ(one.size(), two.size());
  ASSERT_EQ(one.type(), two.type());
  EXPECT_EQ(std::memcmp(one.data, two.data, one.total() * one.elemSize()), 0);
  // And the render is not trivial (city seen, sky seen).
  std::vector<cv::Mat> channels;
  cv::split(one, channels);
  const double covered = cv::mean(channels[4])[0];
  EXPECT_GT(covered, 0.5);
}

TEST(RenderViewTest, SampleParallelMatchesSerialSample) {
  const auto city = MakeBuiltinScene("city", 2);
  std::vector<glc::Ray> rays;
  for (int i = 0; i < 3000; ++i) {
    rays.push_back({{-100.0 + 0.07 * i, 20, 70}, {0.1, 0.2 - 0.0001 * i, -1}});
  }
  std::vector<RaySample> serial(rays.size()), parallel(rays.size());
  city->Sample(rays, serial);
  SampleParallel(*city, rays, parallel);
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_EQ(serial[i].rgb, parallel[i].rgb) << i;
    ASSERT_EQ(serial[i].depth, parallel[i].depth) << i;
  }
}

}  // namespace
}  // namespace rayspace::scene

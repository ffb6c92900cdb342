// The default mosaic frame (mosaic/mosaic_frame.h): a single pinhole fragment —
// a source view, or the same camera given as three generator rays — renders as
// that pinhole's own image (every pixel's ray is the camera's ray through that
// pixel), where the mean of the generator directions warps it by pixels.
#include "mosaic/mosaic_frame.h"

#include <gtest/gtest.h>

#include <cmath>

#include "base/error.h"
#include "calib/camera.h"
#include "glc/plane.h"
#include "mosaic/fragment.h"
#include "mosaic/ray_mesh.h"
#include "test_doubles.h"
#include "tests/pinhole_camera.h"

namespace rayspace::mosaic {
namespace {

constexpr int kWidth = 640, kHeight = 480;

// A camera looking down and forward, rolled: nothing lines up with the axes.
calib::Camera TiltedCamera() {
  calib::Camera camera = testing::NadirCamera(Eigen::Vector3d(3, -2, 50), kWidth, kHeight, 420);
  camera.intrinsics.cx = 300;
  camera.intrinsics.cy = 260;
  camera.world_from_cam.linear() =
      Eigen::AngleAxisd(0.35, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix() *
      camera.world_from_cam.linear();
  return camera;
}

Layout GlcLayout(const calib::Camera& camera, const std::array<Eigen::Vector2d, 3>& pixels) {
  Layout layout;
  layout.width = kWidth;
  layout.height = kHeight;
  layout.cell_px = 32;
  FragmentSpec spec;
  spec.kind = FragmentKind::kGlc;
  spec.width = kWidth;
  spec.height = kHeight;
  for (int i = 0; i < 3; ++i) {
    const glc::Ray ray = calib::PixelToRay(camera, pixels[i]);
    spec.generators[i] = {pixels[i], ray.origin, ray.direction};
  }
  layout.fragments.push_back(spec);
  return layout;
}

// Largest distance (pixels) between an output pixel and where its mesh ray
// meets the camera's image, over a grid of pixels.
double MaxReprojection(const RayMesh& mesh, const calib::Camera& camera) {
  double worst = 0;
  for (int y = 0; y < mesh.height; y += 7) {
    for (int x = 0; x < mesh.width; x += 7) {
      const int triangle = TriangleAt(mesh, x, y);
      const Eigen::Vector4d stuv = TriangleRayMap(mesh, triangle) * Eigen::Vector3d(x, y, 1);
      const glc::Ray ray = glc::FromTwoPlane(mesh.frame, stuv);
      const auto pixel =
          calib::ProjectToPixel(camera, ray.origin + 10 * ray.direction.normalized());
      if (!pixel) return 1e9;
      worst = std::max(worst, (*pixel - Eigen::Vector2d(x, y)).norm());
    }
  }
  return worst;
}

TEST(MosaicFrame, PinholeGivenAsThreeGeneratorsRendersAsItsCamera) {
  const calib::Camera camera = TiltedCamera();
  const calib::Sequence sequence = testing::MakeSequence({camera});
  for (const auto& pixels :
       {std::array<Eigen::Vector2d, 3>{Eigen::Vector2d(0, 0), Eigen::Vector2d(kWidth - 1, 0),
                                       Eigen::Vector2d(0, kHeight - 1)},
        std::array<Eigen::Vector2d, 3>{Eigen::Vector2d(100, 50), Eigen::Vector2d(500, 420),
                                       Eigen::Vector2d(600, 30)}}) {
    const Layout layout = GlcLayout(camera, pixels);
    const RayMesh mesh = BuildMesh(layout, sequence);
    EXPECT_NEAR(mesh.frame.world_from_frame.linear().col(2).dot(calib::OpticalAxis(camera)), 1.0,
                1e-9);
    EXPECT_LT(MaxReprojection(mesh, camera), 1e-5);

    // The frame of the mean generator direction (the former default) warps it.
    Layout mean_frame = layout;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& g : layout.fragments[0].generators) mean += g.direction.normalized();
    mean_frame.frame = FrameSpec{calib::CameraCenter(camera), mean.normalized(), 50};
    EXPECT_GT(MaxReprojection(BuildMesh(mean_frame, sequence), camera), 3.0);
  }
}

TEST(MosaicFrame, ViewFragmentFrameIsNormalToItsImagePlane) {
  const calib::Camera camera = TiltedCamera();
  const calib::Sequence sequence = testing::MakeSequence({camera});
  Layout layout;
  layout.width = kWidth;
  layout.height = kHeight;
  layout.cell_px = 64;
  FragmentSpec spec;
  spec.view = sequence.views[0].id;
  layout.fragments.push_back(spec);
  const RayMesh mesh = BuildMesh(layout, sequence);
  EXPECT_NEAR(mesh.frame.world_from_frame.linear().col(2).dot(calib::OpticalAxis(camera)), 1.0,
              1e-12);
  // Affine interpolation over 64 px cells is exact in that frame (no distortion).
  EXPECT_LT(MaxReprojection(mesh, camera), 1e-6);
}

TEST(MosaicFrame, SpacingReachesTheProxyPlaneInAnyOrientation) {
  // A camera 30 m in front of a wall x = 0, looking along -x.
  const calib::Camera camera = test_support::PinholeCamera(
      64, 48, 50,
      calib::LookAt(Eigen::Vector3d(30, 0, 2), -Eigen::Vector3d::UnitX(),
                    Eigen::Vector3d::UnitZ()));
  const calib::Sequence sequence = testing::MakeSequence({camera});
  Layout layout;
  layout.width = 64;
  layout.height = 48;
  layout.radiance.plane =
      glc::Plane{Eigen::Vector3d(0, 5, 5), Eigen::Vector3d(-3, 0, 0).normalized()};
  FragmentSpec spec;
  spec.view = sequence.views[0].id;
  layout.fragments.push_back(spec);
  const RayMesh mesh = BuildMesh(layout, sequence);
  EXPECT_NEAR(mesh.frame.spacing, 30, 1e-9);
}

}  // namespace
}  // namespace rayspace::mosaic

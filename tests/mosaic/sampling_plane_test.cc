// Sampling planes (paper section 5): the weighted pixel-to-ray map, the Ceres fit
// with model selection, and the distortion measure.
#include "mosaic/sampling_plane.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "base/error.h"
#include "calib/camera.h"
#include "glc/ray.h"

namespace rayspace::mosaic {
namespace {

// An oblique pinhole over the ground plane z = 0: 50 m up, pitched 40 degrees
// from nadir, 320x240 pixels, 70 degrees horizontal field of view.
calib::Camera ObliqueCamera() {
  calib::Camera camera;
  camera.width = 320;
  camera.height = 240;
  const double focal_px = 160 / std::tan(35 * M_PI / 180);
  camera.intrinsics = {focal_px, focal_px, 159.5, 119.5, 0, {}};
  Eigen::Matrix3d nadir;  // columns: camera x, y, z in world
  nadir << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Matrix3d pitch =
      Eigen::AngleAxisd(40 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  camera.world_from_cam.linear() = nadir * pitch;
  camera.world_from_cam.translation() = Eigen::Vector3d(0, 0, 50);
  return camera;
}

// A mesh over the camera's image whose vertex rays are the camera's exact rays, in
// a frame whose uv plane passes through the centre (z_ref = 0) and whose normal is
// the optical axis, so that the ground is a tilted plane in frame coordinates.
RayMesh CameraMesh(const calib::Camera& camera, int cell_px) {
  const Eigen::Vector3d axis = camera.world_from_cam.linear().col(2);
  RayMesh mesh = MakeGrid(camera.width, camera.height, cell_px,
                          glc::MakeTwoPlaneFrame(axis, calib::CameraCenter(camera), 50.0));
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    mesh.vertices[v].stuv =
        glc::ToTwoPlane(mesh.frame, calib::PixelToRay(camera, mesh.positions[v]));
    mesh.vertices[v].covered = true;
    mesh.vertices[v].single_fragment = 0;
  }
  return mesh;
}

// Frame depth where each vertex ray meets the world plane z = ground_z (x < step_x)
// or z = ground_z + step_height (x >= step_x, a raised block).
std::vector<std::optional<double>> GroundDepths(const RayMesh& mesh, double step_x = 1e9,
                                                double step_height = 0) {
  std::vector<std::optional<double>> depths(mesh.vertices.size());
  for (size_t v = 0; v < depths.size(); ++v) {
    const glc::Ray ray = glc::FromTwoPlane(mesh.frame, mesh.vertices[v].stuv);
    double t = -ray.origin.z() / ray.direction.z();
    const Eigen::Vector3d ground = ray.origin + t * ray.direction;
    if (ground.x() >= step_x) t = (step_height - ray.origin.z()) / ray.direction.z();
    depths[v] = glc::FrameFromWorld(mesh.frame, ray.origin + t * ray.direction).z();
  }
  return depths;
}

TEST(SamplingMapTest, UniformWeightsAreTheAffineMap) {
  const RayMesh mesh = CameraMesh(ObliqueCamera(), 40);
  std::mt19937 random(7);
  std::uniform_real_distribution<double> unit(0.05, 0.9);
  for (int triangle = 0; triangle < static_cast<int>(mesh.triangles.size()); triangle += 7) {
    const auto& tri = mesh.triangles[static_cast<size_t>(triangle)];
    const double a = unit(random), b = unit(random) * (1 - a);
    const Eigen::Vector2d q = a * mesh.positions[static_cast<size_t>(tri[0])] +
                              b * mesh.positions[static_cast<size_t>(tri[1])] +
                              (1 - a - b) * mesh.positions[static_cast<size_t>(tri[2])];
    const Eigen::Vector4d affine =
        TriangleRayMap(mesh, triangle) * Eigen::Vector3d(q.x(), q.y(), 1);
    EXPECT_LE((SampledRay(mesh, {}, triangle, q) - affine).norm(), 1e-12);
  }
}

TEST(SamplingMapTest, WeightsKeepSharedEdgesIdentical) {
  RayMesh mesh = CameraMesh(ObliqueCamera(), 40);
  SamplingWeights weights(mesh.vertices.size());
  std::mt19937 random(3);
  std::uniform_real_distribution<double> weight(0.2, 5.0);
  for (double& w : weights) w = weight(random);
  // Triangles 2k and 2k+1 share the cell diagonal v00-v11.
  for (int cell = 0; cell < mesh.cells_x * mesh.cells_y; cell += 5) {
    const auto& lower = mesh.triangles[static_cast<size_t>(2 * cell)];
    const Eigen::Vector2d p0 = mesh.positions[static_cast<size_t>(lower[0])];
    const Eigen::Vector2d p2 = mesh.positions[static_cast<size_t>(lower[2])];
    for (const double a : {0.1, 0.5, 0.77}) {
      const Eigen::Vector2d q = (1 - a) * p0 + a * p2;
      const Eigen::Vector4d r1 = SampledRay(mesh, weights, 2 * cell, q);
      const Eigen::Vector4d r2 = SampledRay(mesh, weights, 2 * cell + 1, q);
      EXPECT_LE((r1 - r2).norm(), 1e-9 * (1 + r1.norm())) << "cell " << cell;
    }
  }
}

TEST(SamplingFitTest, OneTiltedGroundPlaneIsFitWithThreeParametersAndSamplesItUniformly) {
  const RayMesh mesh = CameraMesh(ObliqueCamera(), 40);
  const auto depths = GroundDepths(mesh);
  const SamplingFit fit = FitSamplingDepths(mesh, depths, 0.0, {});
  EXPECT_EQ(fit.model, SamplingModel::kSinglePlane);
  EXPECT_EQ(fit.parameters, 3);
  ASSERT_EQ(fit.trials.size(), 1u);
  EXPECT_LE(fit.median_relative_error, 1e-6);  // the ground is exactly one plane

  // Before: rays spread uniformly over the camera's image plane, so the ground
  // scale varies inside each 40 px triangle (foreshortening). After: uniform on
  // the ground plane; only rounding remains.
  const DistortionStats before = MeasureDistortion(mesh, {}, depths);
  const DistortionStats after = MeasureDistortion(mesh, fit.weights, depths);
  EXPECT_EQ(before.triangles, static_cast<int>(mesh.triangles.size()));
  EXPECT_GT(before.within_triangle_mean, 0.05);
  EXPECT_LT(after.within_triangle_max, 1e-4);

  // Uniform on the plane: the pixel at barycentrics (a, b, c) of a triangle hits
  // the ground at (a, b, c) of the triangle's three ground points.
  const int triangle = 41;  // an interior cell of the 8 x 6 grid
  const auto& tri = mesh.triangles[triangle];
  Eigen::Vector2d q = Eigen::Vector2d::Zero();
  Eigen::Vector3d expected = Eigen::Vector3d::Zero();
  const Eigen::Vector3d bary(0.2, 0.3, 0.5);
  for (int i = 0; i < 3; ++i) {
    const auto v = static_cast<size_t>(tri[static_cast<size_t>(i)]);
    q += bary[i] * mesh.positions[v];
    const glc::Ray ray = glc::FromTwoPlane(mesh.frame, mesh.vertices[v].stuv);
    expected += bary[i] * (ray.origin - ray.origin.z() / ray.direction.z() * ray.direction);
  }
  const glc::Ray ray = glc::FromTwoPlane(mesh.frame, SampledRay(mesh, fit.weights, triangle, q));
  const Eigen::Vector3d hit = ray.origin - ray.origin.z() / ray.direction.z() * ray.direction;
  EXPECT_LE((hit - expected).norm(), 1e-6);  // metres, on a ~100 m footprint
}

TEST(SamplingFitTest, ARaisedBlockNeedsMoreThanOnePlane) {
  const RayMesh mesh = CameraMesh(ObliqueCamera(), 20);
  const auto depths = GroundDepths(mesh, /*step_x=*/5.0, /*step_height=*/20.0);
  const SamplingFit fit = FitSamplingDepths(mesh, depths, 0.0, {});
  ASSERT_GE(fit.trials.size(), 2u);
  EXPECT_EQ(fit.trials[0].model, SamplingModel::kSinglePlane);
  EXPECT_GT(fit.trials[0].median_relative_error, 0.02);  // one plane cannot explain a step
  EXPECT_NE(fit.model, SamplingModel::kSinglePlane);
  EXPECT_LT(fit.median_relative_error, fit.trials[0].median_relative_error);
  for (const double w : fit.weights) EXPECT_GT(w, 0);
  // Per-vertex depths follow the step closely where the data is.
  SamplingOptions per_vertex;
  per_vertex.force_model = SamplingModel::kPerVertex;
  const SamplingFit fine = FitSamplingDepths(mesh, depths, 0.0, per_vertex);
  EXPECT_EQ(fine.model, SamplingModel::kPerVertex);
  EXPECT_EQ(fine.parameters, static_cast<int>(mesh.vertices.size()));
  EXPECT_LT(fine.median_relative_error, 0.01);
}

TEST(SamplingFitTest, APlaneThatFitsMostVerticesButMissesTheRestIsNotAccepted) {
  // The ground, except that 3 vertices in 10, spread over the image, see
  // something 40% nearer or farther (alternately): the plane fits the other 70%
  // exactly, so its median error is 0, but its 90th percentile is 40%.
  const RayMesh mesh = CameraMesh(ObliqueCamera(), 20);
  auto depths = GroundDepths(mesh);
  for (size_t v = 0; v < depths.size(); ++v) {
    if (v % 10 < 3) *depths[v] *= (v % 20 < 10) ? 0.6 : 1.4;
  }
  const SamplingFit fit = FitSamplingDepths(mesh, depths, 0.0, {});
  ASSERT_GE(fit.trials.size(), 2u);
  const SamplingFit::Trial& plane = fit.trials[0];
  EXPECT_EQ(plane.model, SamplingModel::kSinglePlane);
  EXPECT_TRUE(plane.usable) << plane.solver_message;
  EXPECT_LE(plane.median_relative_error, 0.02);  // the median alone would accept it
  EXPECT_GT(plane.p90_relative_error, 0.3);
  EXPECT_NE(fit.model, SamplingModel::kSinglePlane);
}

TEST(SamplingFitTest, NoModelWithinTheTolerancesTakesTheBestAndSaysSo) {
  const RayMesh mesh = CameraMesh(ObliqueCamera(), 20);
  const auto depths = GroundDepths(mesh, /*step_x=*/5.0, /*step_height=*/20.0);
  SamplingOptions strict;
  strict.tolerance = strict.tolerance_p90 = 1e-9;  // nothing fits a step that well
  const SamplingFit fit = FitSamplingDepths(mesh, depths, 0.0, strict);
  EXPECT_FALSE(fit.within_tolerance);
  ASSERT_EQ(fit.trials.size(), 3u);
  for (const SamplingFit::Trial& trial : fit.trials) {
    EXPECT_LE(fit.p90_relative_error, trial.p90_relative_error);  // the best one
  }
}

TEST(SamplingFitTest, NoSceneDepthIsAnInputError) {
  const RayMesh mesh = CameraMesh(ObliqueCamera(), 80);
  const std::vector<std::optional<double>> none(mesh.vertices.size());
  EXPECT_THROW(FitSamplingDepths(mesh, none, 0.0, {}), InputError);
  // Scene behind the reference plane counts as no depth.
  const std::vector<std::optional<double>> behind(mesh.vertices.size(), -1.0);
  EXPECT_THROW(FitSamplingDepths(mesh, behind, 0.0, {}), InputError);
}

}  // namespace
}  // namespace rayspace::mosaic

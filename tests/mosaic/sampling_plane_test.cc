// Sampling planes (paper section 5): the weighted pixel-to-ray map, the Ceres fit
// with model selection, and the distortion measure.
#include "mosaic/sampling_plane.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <utility>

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

TEST(SamplingFitTest, WeightsTakeEachVertexRaysOwnCentreOfProjection) {
  // The frame's uv plane 30 m behind the camera (frame depth 0.6 at the centre, with
  // 50 m spacing), as for a turntable view that sits off the frame's mean: the
  // weights measure depth from the camera's centre, not from z_ref.
  const calib::Camera camera = ObliqueCamera();
  const Eigen::Vector3d axis = camera.world_from_cam.linear().col(2);
  RayMesh mesh =
      MakeGrid(camera.width, camera.height, 40,
               glc::MakeTwoPlaneFrame(axis, calib::CameraCenter(camera) - 30 * axis, 50.0));
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    mesh.vertices[v].stuv =
        glc::ToTwoPlane(mesh.frame, calib::PixelToRay(camera, mesh.positions[v]));
    mesh.vertices[v].covered = true;
  }
  const std::vector<double> centres = CentreDepths(mesh, 0.0);
  for (const double c : centres) EXPECT_NEAR(c, 0.6, 1e-9);
  const auto depths = GroundDepths(mesh);
  const SamplingFit fit = FitSamplingDepths(mesh, depths, 0.0, {});
  EXPECT_EQ(fit.model, SamplingModel::kSinglePlane);
  EXPECT_GT(MeasureDistortion(mesh, {}, depths).within_triangle_mean, 0.05);
  EXPECT_LT(MeasureDistortion(mesh, fit.weights, depths).within_triangle_max, 1e-4);
  // Parallel neighbours (no centre) keep the reference depth.
  RayMesh parallel = MakeGrid(80, 80, 40, mesh.frame);
  for (size_t v = 0; v < parallel.vertices.size(); ++v) {
    const Eigen::Vector2d p = parallel.positions[v];
    parallel.vertices[v].stuv = Eigen::Vector4d(p.x() + 0.1, p.y(), p.x(), p.y());
    parallel.vertices[v].covered = true;
  }
  for (const double c : CentreDepths(parallel, 0.25)) EXPECT_EQ(c, 0.25);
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

// ObliqueCamera turned 90 degrees about its optical axis: the ground's depth
// varies along the image's x only, so a column of vertices has one weight.
calib::Camera RolledCamera() {
  calib::Camera camera = ObliqueCamera();
  camera.world_from_cam.linear() =
      camera.world_from_cam.linear() *
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return camera;
}

// The camera mesh of CameraMesh (RolledCamera) as one copied source view, except
// two vertical bands of blended vertices, vertex columns [0, 7] and [11, 13] of the
// 16 x 12 cells of 20 px, whose triangles the tiler looks up by ray.
RayMesh BandedMesh() {
  const calib::Camera camera = RolledCamera();
  RayMesh mesh = CameraMesh(camera, 20);
  MeshFragmentInfo view;
  view.name = "view";
  view.view_index = 0;
  view.camera = camera;
  mesh.fragments = {view};
  for (int j = 0; j <= mesh.cells_y; ++j) {
    for (int i = 0; i <= mesh.cells_x; ++i) {
      if (i <= 7 || (i >= 11 && i <= 13)) {
        mesh.vertices[static_cast<size_t>(VertexIndex(mesh, i, j))].single_fragment = -1;
      }
    }
  }
  return mesh;
}

TEST(RegionalSamplingTest, WeightsAreKeptOnlyWhereTheyHelpAndKeepC0) {
  const RayMesh mesh = BandedMesh();
  const auto depths = GroundDepths(mesh);
  // Fitted weights: the ground plane's (which remove the distortion) in the left
  // band, random ones (which add distortion) in the right band.
  SamplingWeights fitted = FitSamplingDepths(mesh, depths, 0.0, {}).weights;
  std::mt19937 random(11);
  std::uniform_real_distribution<double> weight(0.2, 5.0);
  for (size_t v = 0; v < fitted.size(); ++v) {
    if (mesh.positions[v].x() > 10.5 * 20) fitted[v] = weight(random);
  }
  const RegionalSampling result = ApplyWhereTheyHelp(mesh, fitted, depths, /*copy_path=*/true);

  // Two regions: cells 0..7 and 10..13 of every row.
  ASSERT_EQ(result.regions.size(), 2u);
  const RegionSampling& left = result.regions[0];
  const RegionSampling& right = result.regions[1];
  EXPECT_EQ(left.triangles.size(), 2u * 8 * 12);
  EXPECT_EQ(right.triangles.size(), 2u * 4 * 12);
  EXPECT_TRUE(left.applied);
  // The copy beside it has one weight along its border column, which the scaled
  // ground weights meet: uniform on the ground up to rounding.
  EXPECT_GT(left.within_triangle_mean_before, 0.01);
  EXPECT_LT(left.within_triangle_mean_after, 1e-6);
  EXPECT_LT(left.within_triangle_log_mean_after, left.within_triangle_log_mean_before);
  EXPECT_FALSE(right.applied);
  EXPECT_GT(right.within_triangle_log_mean_fitted, right.within_triangle_log_mean_before);
  EXPECT_EQ(right.within_triangle_mean_after, right.within_triangle_mean_before);
  EXPECT_EQ(result.applied_regions, 1);
  ASSERT_EQ(result.weights.size(), mesh.vertices.size());

  // Copied triangles and the region not applied: three equal weights, so their
  // rays are the affine ones.
  std::vector<bool> uniform(mesh.triangles.size(), false);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    uniform[t] = CopyFragment(mesh, static_cast<int>(t)) >= 0;
  }
  for (const int t : right.triangles) uniform[static_cast<size_t>(t)] = true;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!uniform[t]) continue;
    const auto& tri = mesh.triangles[t];
    EXPECT_EQ(result.weights[static_cast<size_t>(tri[0])],
              result.weights[static_cast<size_t>(tri[1])])
        << t;
    EXPECT_EQ(result.weights[static_cast<size_t>(tri[0])],
              result.weights[static_cast<size_t>(tri[2])])
        << t;
    const Eigen::Vector2d q =
        (mesh.positions[static_cast<size_t>(tri[0])] + mesh.positions[static_cast<size_t>(tri[1])] +
         mesh.positions[static_cast<size_t>(tri[2])]) /
        3;
    const Eigen::Vector4d affine =
        TriangleRayMap(mesh, static_cast<int>(t)) * Eigen::Vector3d(q.x(), q.y(), 1);
    EXPECT_LE((SampledRay(mesh, result.weights, static_cast<int>(t), q) - affine).norm(), 1e-9)
        << t;
  }
  // The applied region's own vertices (shared with no copy) keep the fitted weights
  // up to one factor (ScaleToTheirBorders): the ratios inside its triangles.
  std::optional<double> factor;
  for (const int t : left.triangles) {
    for (const int v : mesh.triangles[static_cast<size_t>(t)]) {
      if (mesh.vertices[static_cast<size_t>(v)].single_fragment >= 0) continue;
      const double k = result.weights[static_cast<size_t>(v)] / fitted[static_cast<size_t>(v)];
      if (!factor) factor = k;
      EXPECT_NEAR(k, *factor, 1e-12 * *factor);
    }
  }

  // C0: every edge shared by two triangles gets the same rays from both.
  std::map<std::pair<int, int>, std::vector<int>> edges;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (int i = 0; i < 3; ++i) {
      const int a = tri[static_cast<size_t>(i)], b = tri[static_cast<size_t>((i + 1) % 3)];
      edges[{std::min(a, b), std::max(a, b)}].push_back(static_cast<int>(t));
    }
  }
  int shared = 0;
  for (const auto& [edge, triangles] : edges) {
    if (triangles.size() != 2) continue;
    ++shared;
    const Eigen::Vector2d p0 = mesh.positions[static_cast<size_t>(edge.first)];
    const Eigen::Vector2d p1 = mesh.positions[static_cast<size_t>(edge.second)];
    for (const double a : {0.1, 0.5, 0.77}) {
      const Eigen::Vector2d q = (1 - a) * p0 + a * p1;
      const Eigen::Vector4d r1 = SampledRay(mesh, result.weights, triangles[0], q);
      const Eigen::Vector4d r2 = SampledRay(mesh, result.weights, triangles[1], q);
      EXPECT_LE((r1 - r2).norm(), 1e-9 * (1 + r1.norm()))
          << "edge " << edge.first << "-" << edge.second;
    }
  }
  EXPECT_GT(shared, 500);

  // Image-wide the distortion drops (the left band), and all-or-nothing weights
  // (uniform over the copies only) would have raised it.
  const DistortionStats before = MeasureDistortion(mesh, {}, depths);
  const DistortionStats after = MeasureDistortion(mesh, result.weights, depths);
  EXPECT_LT(after.within_triangle_mean, before.within_triangle_mean);
  SamplingWeights everywhere = fitted;
  UniformOverCopies(mesh, &everywhere);
  EXPECT_GT(MeasureDistortion(mesh, everywhere, depths).within_triangle_mean,
            before.within_triangle_mean);
}

TEST(RegionalSamplingTest, NoRegionHelpedMeansUniformWeights) {
  const RayMesh mesh = BandedMesh();
  const auto depths = GroundDepths(mesh);
  SamplingWeights fitted(mesh.vertices.size());
  std::mt19937 random(5);
  std::uniform_real_distribution<double> weight(0.2, 5.0);
  for (double& w : fitted) w = weight(random);
  const RegionalSampling result = ApplyWhereTheyHelp(mesh, fitted, depths, /*copy_path=*/true);
  EXPECT_EQ(result.applied_regions, 0);
  EXPECT_TRUE(result.weights.empty());  // the uniform render, bit for bit
  // Without the copy path every covered triangle is looked up: the triangles of
  // the view alone (cells 8, 9, 14, 15 where all three vertices are the view's)
  // and the blended ones (the rest), each split where they do not touch.
  const std::vector<std::vector<int>> regions = RayLookupRegions(mesh, /*copy_path=*/false);
  size_t triangles = 0;
  for (const std::vector<int>& region : regions) triangles += region.size();
  EXPECT_EQ(triangles, mesh.triangles.size());
  EXPECT_EQ(regions.size(), 4u);  // blended: [0, 7] and [10, 13]; the view's: 8..9, 14..15
}

}  // namespace
}  // namespace rayspace::mosaic

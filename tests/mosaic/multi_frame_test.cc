// A mosaic over several two-plane frames (layout "frames", mosaic/ray_mesh.h
// "Several frames"): cell columns interpolated in their own frames, seam
// vertices shared as world rays, the tiling check per triangle in its frame, the
// seams measured, rays that a frame cannot hold refused, and the layout fields.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "base/error.h"
#include "calib/camera.h"
#include "glc/ray.h"
#include "mosaic/io/layout_json.h"
#include "mosaic/layout.h"
#include "mosaic/ray_mesh.h"
#include "mosaic/tiling_check.h"
#include "tests/mosaic/test_doubles.h"

namespace rayspace::mosaic {
namespace {

// One 64 x 32 nadir view over z = 0 from 20 m, the layout split into two frames
// at output column x = 31.5 (a vertex column for 8 px cells), the view's
// principal column (cx = 31.5).
struct Fixture {
  calib::Sequence sequence;
  Layout layout;
};

Fixture TwoFrames(const Eigen::Vector3d& left_normal, const Eigen::Vector3d& right_normal) {
  Fixture f;
  const calib::Camera camera = testing::NadirCamera({0, 0, 20}, 64, 32, 40);
  f.sequence = testing::MakeSequence({camera});
  f.layout.where = "test.json";
  f.layout.sequence = "/views.json";
  f.layout.width = 64;
  f.layout.height = 32;
  f.layout.cell_px = 8;
  FragmentSpec view;
  view.kind = FragmentKind::kView;
  view.view = f.sequence.views[0].id;
  f.layout.fragments.push_back(view);
  f.layout.frames = {{-0.5, 31.5, {Eigen::Vector3d(0, 0, 20), left_normal, 20}},
                     {31.5, 63.5, {Eigen::Vector3d(0, 0, 20), right_normal, 20}}};
  return f;
}

// Two normals tilted by +-a about the view's principal column plane (x = 0,
// the plane the column's rays lie in): mirror images across it.
Eigen::Vector3d Tilted(double degrees) {
  const double a = degrees * std::numbers::pi / 180;
  return {std::sin(a), 0, -std::cos(a)};
}

TEST(MultiFrame, CellColumnsTakeTheirFramesAndSeamVerticesAreTheSameRays) {
  const Fixture f = TwoFrames(Tilted(-20), Tilted(20));
  const RayMesh mesh = BuildMesh(f.layout, f.sequence);
  ASSERT_EQ(mesh.frames.size(), 2u);
  ASSERT_EQ(mesh.column_frame.size(), 8u);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(mesh.column_frame[i], i < 4 ? 0 : 1);
  const calib::Camera& camera = f.sequence.views[0].camera;
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    const int vertex = static_cast<int>(v);
    ASSERT_TRUE(mesh.vertices[v].covered);
    // Every vertex is exactly the view's ray, whichever frame holds it, and
    // converts into the other frame as the same line.
    const glc::Ray want = calib::PixelToRay(camera, mesh.positions[v]);
    for (int k = 0; k < 2; ++k) {
      const glc::Ray got = glc::FromTwoPlane(mesh.frames[k], VertexRayIn(mesh, vertex, k));
      EXPECT_LT(got.direction.normalized().cross(want.direction.normalized()).norm(), 1e-12);
      const Eigen::Vector3d offset = got.origin - want.origin;
      EXPECT_LT(offset.cross(want.direction.normalized()).norm(), 1e-9);
    }
  }
  // A triangle's map reproduces its vertex rays in its own frame.
  const int right_triangle = 2 * 4;  // cell (4, 0): frame 1; its left vertices are seam vertices
  EXPECT_EQ(TriangleFrameIndex(mesh, right_triangle), 1);
  const Eigen::Matrix<double, 4, 3> map = TriangleRayMap(mesh, right_triangle);
  for (int k = 0; k < 3; ++k) {
    const int v = mesh.triangles[right_triangle][k];
    const Eigen::Vector4d at =
        map * Eigen::Vector3d(mesh.positions[v].x(), mesh.positions[v].y(), 1);
    EXPECT_LT((at - VertexRayIn(mesh, v, 1)).norm(), 1e-9);
  }
}

TEST(MultiFrame, TilingPerTriangleAndMirroredSeamsAreExact) {
  // One pinhole everywhere: pinhole triangles of one centre, no violation; the
  // seam's rays lie in the plane x = 0 and the frames are mirror images across it.
  const Fixture mirrored = TwoFrames(Tilted(-20), Tilted(20));
  const TilingReport exact = CheckTiling(BuildMesh(mirrored.layout, mirrored.sequence));
  EXPECT_TRUE(exact.violations.empty());
  EXPECT_EQ(exact.counts[TypeIndex(glc::GlcType::kPinhole)], exact.covered_triangles);
  EXPECT_EQ(exact.torn_edges, 0);
  EXPECT_EQ(exact.seams.edges, 4);  // the four vertical edges on x = 31.5
  EXPECT_LT(exact.seams.max_angle_deg, 1e-9);
  EXPECT_LT(exact.seams.max_line_distance, 1e-9);
  // Not mirrored: the two interpolations of a seam edge differ, and that is measured.
  const Fixture skewed = TwoFrames(Tilted(-20), Eigen::Vector3d(0.3, 0.4, -1).normalized());
  const TilingReport measured = CheckTiling(BuildMesh(skewed.layout, skewed.sequence));
  EXPECT_EQ(measured.seams.edges, 4);
  EXPECT_GT(measured.seams.max_angle_deg, 1e-6);
  EXPECT_LT(measured.seams.max_angle_deg, 1.0);
}

TEST(MultiFrame, AFrameThatCannotHoldItsRaysIsAnError) {
  // The right frame faces sideways: the view's rays there make ~90 degrees with it.
  const Fixture f = TwoFrames(Tilted(0), Eigen::Vector3d(1, 0, 0));
  try {
    BuildMesh(f.layout, f.sequence);
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("frames[1]"), std::string::npos) << error.what();
  }
}

TEST(MultiFrame, LayoutFieldsValidateAndRoundTrip) {
  Fixture f = TwoFrames(Tilted(-20), Tilted(20));
  const nlohmann::json json = LayoutToJson(f.layout, "");
  const Layout back = LayoutFromJson(json, "/", "back.json");
  ASSERT_EQ(back.frames.size(), 2u);
  EXPECT_EQ(back.frames[1].x_begin, 31.5);
  EXPECT_EQ(back.frames[1].x_end, 63.5);
  EXPECT_LT((back.frames[1].frame.normal - Tilted(20)).norm(), 1e-15);

  auto expect_error = [](Layout layout, const std::string& part) {
    try {
      ValidateLayout(layout);
      ADD_FAILURE() << "no error for " << part;
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(part), std::string::npos) << error.what();
    }
  };
  Layout gap = f.layout;
  gap.frames[1].x_begin = 30;
  expect_error(gap, "frames[1].x: must begin at 31.5");
  Layout short_of_edge = f.layout;
  short_of_edge.frames[1].x_end = 60;
  expect_error(short_of_edge, "frames[1].x: the last frame must end at the output's right edge");
  Layout both = f.layout;
  both.frame = FrameSpec{};
  expect_error(both, "not both");
  Layout flat = f.layout;
  flat.frames[0].frame.spacing = 0;
  expect_error(flat, "frames[0].spacing");
}

}  // namespace
}  // namespace rayspace::mosaic

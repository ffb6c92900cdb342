// RayMesh and MeshBuilder: grid geometry, vertex rays (sec. 4.2), Algorithm 1
// blending on the mesh, C0 along shared edges, incremental placement updates.
#include "mosaic/ray_mesh.h"

#include <gtest/gtest.h>

#include <map>
#include <random>

#include "base/error.h"
#include "glc/classify.h"
#include "glc/glc.h"
#include "mosaic/fragment.h"
#include "mosaic/layout.h"
#include "tests/mosaic/test_doubles.h"

namespace rayspace::mosaic {
namespace {

// Rounding of (s,t,u,v) sums of a few terms of size <= ~10.
constexpr double kRayTol = 1e-12;

using testing::GlcFragment;

// World = frame (normal +z, origin 0, spacing 1): (s,t,u,v) = origin + direction
// when origins are on z = 0 and directions have z = 1.
Layout TwoFragmentLayout() {
  Layout layout;
  layout.where = "test.json";
  layout.width = 24;
  layout.height = 16;
  layout.cell_px = 1;
  layout.frame = FrameSpec{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 1.0};
  layout.fragments.push_back(GlcFragment(
      "A", 16, 16,
      {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1.5, 0, 0), Eigen::Vector3d(0, 1.5, 0)},
      {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.1, 0, 1)}));
  FragmentSpec b = GlcFragment(
      "B", 16, 16, {Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(3, 0, 0), Eigen::Vector3d(2, 1, 0)},
      {Eigen::Vector3d(0.2, 0.1, 1), Eigen::Vector3d(-0.2, 0.1, 1), Eigen::Vector3d(0.2, -0.1, 1)});
  b.output_from_fragment = MakePlacement({8, 0});
  layout.fragments.push_back(b);
  return layout;
}

Eigen::Vector4d FragmentRay(const Layout& layout, size_t f, const calib::Sequence& sequence,
                            const RayMesh& mesh, const Eigen::Vector2d& output_pixel) {
  const Fragment fragment = ResolveFragment(layout, f, sequence);
  const FragmentRays rays(fragment, mesh.frame, "test");
  return *rays.At(fragment.output_from_fragment.inverse() * output_pixel);
}

TEST(MakeGrid, VerticesCoverTheImageAndTrianglesArePositive) {
  const RayMesh mesh = MakeGrid(37, 20, 8, glc::TwoPlaneFrame{});
  EXPECT_EQ(mesh.cells_x, 5);
  EXPECT_EQ(mesh.cells_y, 3);
  EXPECT_EQ(mesh.positions.size(), 6u * 4u);
  EXPECT_EQ(mesh.triangles.size(), 5u * 3u * 2u);
  EXPECT_EQ(mesh.positions[VertexIndex(mesh, 0, 0)], Eigen::Vector2d(-0.5, -0.5));
  EXPECT_EQ(mesh.positions[VertexIndex(mesh, 5, 3)], Eigen::Vector2d(36.5, 19.5));
  EXPECT_EQ(mesh.positions[VertexIndex(mesh, 4, 2)], Eigen::Vector2d(31.5, 15.5));
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector2d a = mesh.positions[t[1]] - mesh.positions[t[0]];
    const Eigen::Vector2d b = mesh.positions[t[2]] - mesh.positions[t[0]];
    EXPECT_GT(a.x() * b.y() - a.y() * b.x(), 0);
  }
}

TEST(MakeGrid, TriangleAtFindsTheContainingTriangle) {
  const RayMesh mesh = MakeGrid(37, 20, 8, glc::TwoPlaneFrame{});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(-0.5, 36.5), uy(-0.5, 19.5);
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    const auto& t = mesh.triangles[TriangleAt(mesh, p.x(), p.y())];
    // Barycentric coordinates all >= 0 (within rounding).
    Eigen::Matrix3d m;
    for (int i = 0; i < 3; ++i) m.col(i) << mesh.positions[t[i]], 1.0;
    const Eigen::Vector3d bary = m.inverse() * Eigen::Vector3d(p.x(), p.y(), 1);
    EXPECT_GE(bary.minCoeff(), -1e-12) << p.transpose();
  }
}

TEST(MeshBuilder, ExclusiveRegionGetsTheFragmentsExactRay) {
  const Layout layout = TwoFragmentLayout();
  const calib::Sequence sequence;
  const MeshBuilder builder(layout, sequence);
  const RayMesh& mesh = builder.mesh();
  // x = 3.5 is covered by A only (B starts at 7.5); x = 19.5 by B only.
  for (int j = 0; j <= mesh.cells_y; ++j) {
    const int va = VertexIndex(mesh, 4, j), vb = VertexIndex(mesh, 20, j);
    ASSERT_TRUE(mesh.vertices[va].covered);
    EXPECT_EQ(mesh.vertices[va].single_fragment, 0);
    EXPECT_EQ(mesh.vertices[va].stuv, FragmentRay(layout, 0, sequence, mesh, mesh.positions[va]));
    EXPECT_EQ(mesh.vertices[vb].single_fragment, 1);
    EXPECT_EQ(mesh.vertices[vb].stuv, FragmentRay(layout, 1, sequence, mesh, mesh.positions[vb]));
  }
  // Hand check of A's ray at output (3.5, 7.5): bary (a, b) = (3.5/15, 7.5/15):
  // origin = (1.5 a, 1.5 b, 0), direction = (0.1 (1-a-b) ... ) -> stuv.
  const Eigen::Vector2d p(3.5, 7.5);
  const double a = 3.5 / 15, b = 7.5 / 15, c = 1 - a - b;
  const Eigen::Vector4d expected(1.5 * a + 0.1 * b, 1.5 * b, 1.5 * a, 1.5 * b);
  // Generators (s,t,u,v): g1 = (0,0,0,0), g2 = (1.5,0,1.5,0), g3 = (0.1,1.5,0,1.5).
  const Eigen::Vector4d by_hand = c * Eigen::Vector4d(0, 0, 0, 0) +
                                  a * Eigen::Vector4d(1.5, 0, 1.5, 0) +
                                  b * Eigen::Vector4d(0.1, 1.5, 0, 1.5);
  EXPECT_NEAR((expected - by_hand).norm(), 0, kRayTol);
  const int v = VertexIndex(mesh, 4, 8);
  EXPECT_EQ(mesh.positions[v], p);
  EXPECT_NEAR((mesh.vertices[v].stuv - by_hand).norm(), 0, kRayTol);
}

TEST(MeshBuilder, SymmetricOverlapGetsTheMidpointRay) {
  const Layout layout = TwoFragmentLayout();
  const calib::Sequence sequence;
  const MeshBuilder builder(layout, sequence);
  const RayMesh& mesh = builder.mesh();
  // Overlap x in [7.5, 15.5]; exclusive parts end at 7.5 (A) and start at 15.5 (B).
  for (int j = 0; j <= mesh.cells_y; ++j) {
    const int mid = VertexIndex(mesh, 12, j);  // x = 11.5: d_A = d_B = 4
    const Eigen::Vector2d p = mesh.positions[mid];
    const Eigen::Vector4d ra = FragmentRay(layout, 0, sequence, mesh, p);
    const Eigen::Vector4d rb = FragmentRay(layout, 1, sequence, mesh, p);
    EXPECT_EQ(mesh.vertices[mid].single_fragment, -1);
    EXPECT_NEAR((mesh.vertices[mid].stuv - 0.5 * (ra + rb)).norm(), 0, kRayTol) << j;
    const int quarter = VertexIndex(mesh, 10, j);  // x = 9.5: d_A = 2, d_B = 6
    const Eigen::Vector2d q = mesh.positions[quarter];
    const Eigen::Vector4d qa = FragmentRay(layout, 0, sequence, mesh, q);
    const Eigen::Vector4d qb = FragmentRay(layout, 1, sequence, mesh, q);
    EXPECT_NEAR((mesh.vertices[quarter].stuv - (0.75 * qa + 0.25 * qb)).norm(), 0, kRayTol);
    // On the edge of B's exclusive part (x = 15.5): B's ray exactly, weight 1.
    const int edge = VertexIndex(mesh, 16, j);
    EXPECT_EQ(mesh.vertices[edge].single_fragment, 1);
  }
  EXPECT_EQ(builder.stats().blended_vertices, 9 * 17);  // x = 7.5 .. 15.5, 17 rows
}

TEST(MeshBuilder, AdjacentTrianglesAgreeAlongSharedEdges) {
  Layout layout = TwoFragmentLayout();
  layout.cell_px = 3;
  layout.fragments[1].output_from_fragment = MakePlacement({7.3, -1.2}, 17.0, {0.9, 1.1});
  const calib::Sequence sequence;
  const RayMesh mesh = BuildMesh(layout, sequence);
  // Every pair of triangles sharing two vertices, both covered: evaluate both
  // triangles' affine maps at points along the shared edge.
  std::map<std::pair<int, int>, std::vector<int>> edges;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k], b = tri[(k + 1) % 3];
      edges[{std::min(a, b), std::max(a, b)}].push_back(static_cast<int>(t));
    }
  }
  int checked = 0;
  for (const auto& [edge, tris] : edges) {
    if (tris.size() != 2) continue;
    bool covered = true;
    for (int t : tris) {
      for (int v : mesh.triangles[t]) covered = covered && mesh.vertices[v].covered;
    }
    if (!covered) continue;
    const auto m0 = TriangleRayMap(mesh, tris[0]);
    const auto m1 = TriangleRayMap(mesh, tris[1]);
    for (double s : {0.0, 0.25, 0.5, 0.9, 1.0}) {
      const Eigen::Vector2d p =
          (1 - s) * mesh.positions[edge.first] + s * mesh.positions[edge.second];
      const Eigen::Vector3d h(p.x(), p.y(), 1);
      const Eigen::Vector4d r0 = m0 * h, r1 = m1 * h;
      EXPECT_NEAR((r0 - r1).norm(), 0, 1e-12 * (1 + r0.norm()));
    }
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

TEST(MeshBuilder, PlacementChangeRecomputesOnlyTheMovedFragment) {
  Layout layout = TwoFragmentLayout();
  layout.width = 60;
  // A third fragment far from the other two: its rays must stay cached.
  FragmentSpec c = layout.fragments[0];
  c.name = "C";
  c.output_from_fragment = MakePlacement({40, 0});
  layout.fragments.push_back(c);
  const calib::Sequence sequence;
  MeshBuilder builder(layout, sequence);
  const int64_t initial = builder.stats().ray_evaluations;
  EXPECT_EQ(initial, 3 * 17 * 17);  // cell 1: 17 x 17 vertices per 16 px fragment
  const RayMesh before = builder.mesh();

  // Move B by 2 px: only B's 17 x 17 vertex rays are evaluated again.
  const Eigen::Affine2d moved = MakePlacement({10, 0});
  builder.SetPlacement(1, moved);
  EXPECT_EQ(builder.stats().ray_evaluations - initial, 17 * 17);
  // C's vertices are untouched (not even re-blended): identical rays.
  for (int j = 0; j <= 16; ++j) {
    for (int i = 41; i <= 56; ++i) {
      const int v = VertexIndex(before, i, j);
      EXPECT_EQ(builder.mesh().vertices[v].stuv, before.vertices[v].stuv);
    }
  }
  EXPECT_LT(builder.stats().reblended_vertices, 2 * 17 * 17);

  // The incremental result equals a mesh built from scratch with the new placement.
  layout.fragments[1].output_from_fragment = moved;
  const RayMesh fresh = BuildMesh(layout, sequence);
  ASSERT_EQ(fresh.vertices.size(), builder.mesh().vertices.size());
  for (size_t v = 0; v < fresh.vertices.size(); ++v) {
    EXPECT_EQ(fresh.vertices[v].covered, builder.mesh().vertices[v].covered) << v;
    EXPECT_EQ(fresh.vertices[v].single_fragment, builder.mesh().vertices[v].single_fragment) << v;
    EXPECT_NEAR((fresh.vertices[v].stuv - builder.mesh().vertices[v].stuv).norm(), 0, kRayTol);
  }
}

TEST(MeshBuilder, BadPlacementUpdatesLeaveTheMeshUnchanged) {
  const Layout layout = TwoFragmentLayout();
  const calib::Sequence sequence;
  MeshBuilder builder(layout, sequence);
  const RayMesh before = builder.mesh();
  Eigen::Affine2d nan = Eigen::Affine2d::Identity();
  nan.matrix()(0, 2) = std::nan("");
  EXPECT_THROW(builder.SetPlacement(1, nan), InputError);
  EXPECT_THROW(builder.SetPlacement(1, MakePlacement({500, 0})), InputError);
  EXPECT_THROW(builder.SetPlacement(1, MakePlacement({0, 0}, 0, {0, 1})), InputError);
  for (size_t v = 0; v < before.vertices.size(); ++v) {
    EXPECT_EQ(before.vertices[v].stuv, builder.mesh().vertices[v].stuv);
  }
}

TEST(MeshBuilder, UncoveredVerticesAreFlagged) {
  Layout layout = TwoFragmentLayout();
  layout.height = 30;
  const RayMesh mesh = BuildMesh(layout, calib::Sequence{});
  for (int i = 0; i <= mesh.cells_x; ++i) {
    EXPECT_FALSE(mesh.vertices[VertexIndex(mesh, i, 20)].covered);
    EXPECT_EQ(mesh.vertices[VertexIndex(mesh, i, 20)].single_fragment, -1);
  }
}

TEST(MeshBuilder, SourceViewVerticesAreExactPixelRays) {
  const calib::Camera camera = testing::NadirCamera({1, 2, 10}, 40, 30, 35);
  const calib::Sequence sequence = testing::MakeSequence({camera});
  Layout layout;
  layout.where = "test.json";
  layout.width = 60;
  layout.height = 50;
  layout.cell_px = 7;
  FragmentSpec f;
  f.kind = FragmentKind::kView;
  f.view = "0000";
  f.output_from_fragment = MakePlacement({12, 9}, 30, {1.2, 0.8});
  layout.fragments.push_back(f);
  const RayMesh mesh = BuildMesh(layout, sequence);
  int covered = 0;
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (!mesh.vertices[v].covered) continue;
    ++covered;
    const Eigen::Vector2d p = f.output_from_fragment.inverse() * mesh.positions[v];
    const glc::Ray expected = calib::PixelToRay(camera, p);
    const glc::Ray got = glc::FromTwoPlane(mesh.frame, mesh.vertices[v].stuv);
    // Same line: the centre lies on it, and the directions are parallel.
    const Eigen::Vector3d d = got.direction.normalized();
    const Eigen::Vector3d to_centre = expected.origin - got.origin;
    EXPECT_NEAR((to_centre - to_centre.dot(d) * d).norm(), 0, 1e-9);
    EXPECT_NEAR((d - expected.direction).norm(), 0, 1e-12);
  }
  EXPECT_GT(covered, 20);
}

// Synthesised fragments are true GLCs of their kind: every triangle of a
// pushbroom fragment classifies as pushbroom, of an xslit fragment as xslit.
TEST(MeshBuilder, PushbroomAndXslitFragmentsClassifyAsSuch) {
  const calib::Sequence sequence =
      testing::MakeSequence({testing::NadirCamera({-30, 5, 80}, 64, 48, 60),
                             testing::NadirCamera({30, 5, 80}, 64, 48, 60)});
  for (const auto& [kind, expected] :
       {std::pair{FragmentKind::kPushbroom, glc::GlcType::kPushbroom},
        std::pair{FragmentKind::kXslit, glc::GlcType::kXslit}}) {
    Layout layout;
    layout.where = "test.json";
    layout.width = 120;
    layout.height = 60;
    layout.cell_px = 10;
    FragmentSpec f;
    f.kind = kind;
    f.from_view = "0000";
    f.to_view = "0001";
    f.width = 120;
    f.height = 60;
    f.second_slit_distance = 150;
    layout.fragments.push_back(f);
    const RayMesh mesh = BuildMesh(layout, sequence);
    int classified = 0;
    for (const auto& tri : mesh.triangles) {
      glc::Glc camera{
          mesh.frame,
          {mesh.vertices[tri[0]].stuv, mesh.vertices[tri[1]].stuv, mesh.vertices[tri[2]].stuv}};
      EXPECT_EQ(glc::Classify(camera).type, expected) << ToString(kind);
      ++classified;
    }
    EXPECT_EQ(classified, 12 * 6 * 2);
  }
}

}  // namespace
}  // namespace rayspace::mosaic

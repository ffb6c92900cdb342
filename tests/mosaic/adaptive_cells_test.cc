// Adaptive cells (mosaic/adaptive_cells.h): large cells where the ray field is
// linear, small ones where Algorithm 1's blend curves, coverage borders kept at
// the fine grid, and the fine grid's rays kept at every vertex.
#include "mosaic/adaptive_cells.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "base/error.h"
#include "calib/sequence.h"
#include "mosaic/io/layout_json.h"
#include "mosaic/layout.h"
#include "mosaic/ray_mesh.h"
#include "tests/mosaic/test_doubles.h"

namespace rayspace::mosaic {
namespace {

using testing::GlcFragment;

// A: 160 x 64 at the left, B: 160 x 64 from x = 96; they overlap in x 96..159,
// where Algorithm 1 blends their rays with weights 1/d (curved in x). Inside each
// fragment's own part the rays are affine in the pixel (a GLC). About 0.01 frame
// units per pixel on both planes (frame: normal +z, origin 0, spacing 1).
Layout OverlapLayout() {
  Layout layout;
  layout.where = "adaptive.json";
  layout.width = 256;
  layout.height = 64;
  layout.frame = FrameSpec{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 1.0};
  layout.adaptive_cells = AdaptiveCellSpec{2, 32, 0.05};
  layout.fragments.push_back(GlcFragment(
      "A", 160, 64,
      {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1.59, 0, 0), Eigen::Vector3d(0, 0.63, 0)},
      {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.05, 0, 1)}));
  FragmentSpec b = GlcFragment(
      "B", 160, 64,
      {Eigen::Vector3d(1.0, 0, 0), Eigen::Vector3d(2.6, 0, 0), Eigen::Vector3d(1.0, 0.64, 0)},
      {Eigen::Vector3d(0.2, 0.1, 1), Eigen::Vector3d(-0.2, 0.1, 1), Eigen::Vector3d(0.2, -0.1, 1)});
  b.output_from_fragment = MakePlacement({96, 0});
  layout.fragments.push_back(b);
  return layout;
}

Layout Uniform(Layout layout, int cell_px) {
  layout.adaptive_cells.reset();
  layout.cell_px = cell_px;
  return layout;
}

std::vector<double> Widths(const std::vector<double>& lines) {
  std::vector<double> out;
  for (size_t k = 0; k + 1 < lines.size(); ++k) out.push_back(lines[k + 1] - lines[k]);
  return out;
}

// The adapted mesh's ray at output point p: its triangle's affine map.
Eigen::Vector4d InterpolatedRay(const RayMesh& mesh, const Eigen::Vector2d& p) {
  return TriangleRayMap(mesh, TriangleAt(mesh, p.x(), p.y())) * p.homogeneous();
}

TEST(AdaptiveCells, LinearRaysGetTheLargestCells) {
  Layout layout = OverlapLayout();
  layout.fragments.pop_back();  // A alone: affine rays
  layout.width = 160;
  const calib::Sequence none;
  const MeshBuilder builder(layout, none);
  const RayMesh& mesh = builder.mesh();
  ASSERT_NE(builder.adaptation(), nullptr);
  EXPECT_EQ(mesh.cell_px, 0);
  EXPECT_EQ(mesh.cells_x, 5);  // 160 / 32
  EXPECT_EQ(mesh.cells_y, 2);  // 64 / 32
  EXPECT_EQ(builder.adaptation()->fine_cells, 80 * 32);
  // Affine rays interpolate exactly: only rounding is left.
  EXPECT_LT(builder.adaptation()->max_error_px, 1e-9);
}

TEST(AdaptiveCells, CellsShrinkOnlyWhereTheBlendCurves) {
  const Layout layout = OverlapLayout();
  const calib::Sequence none;
  const MeshBuilder builder(layout, none);
  const RayMesh& mesh = builder.mesh();
  const std::vector<double> widths = Widths(mesh.column_x);
  double narrowest_overlap = 1e9, narrowest_outside = 1e9;
  for (size_t i = 0; i < widths.size(); ++i) {
    const double x0 = mesh.column_x[i], x1 = mesh.column_x[i + 1];
    // Cells that reach into the overlap (and its borders, where coverage of
    // A and B ends) against cells wholly inside one fragment's own part.
    if (x1 > 95 && x0 < 161) {
      narrowest_overlap = std::min(narrowest_overlap, widths[i]);
    } else {
      narrowest_outside = std::min(narrowest_outside, widths[i]);
    }
  }
  EXPECT_EQ(narrowest_outside, 32);
  EXPECT_LT(narrowest_overlap, 32);
  EXPECT_LT(builder.adaptation()->cells, builder.adaptation()->fine_cells / 4);
  EXPECT_LE(builder.adaptation()->max_error_px, layout.adaptive_cells->tolerance_px);
}

TEST(AdaptiveCells, VertexRaysAreTheFineGridsRays) {
  const Layout layout = OverlapLayout();
  const calib::Sequence none;
  const RayMesh adapted = BuildMesh(layout, none);
  const RayMesh fine = BuildMesh(Uniform(layout, 2), none);
  for (size_t v = 0; v < adapted.positions.size(); ++v) {
    const Eigen::Vector2d& p = adapted.positions[v];
    const int i = static_cast<int>(std::lround((p.x() + 0.5) / 2));
    const int j = static_cast<int>(std::lround((p.y() + 0.5) / 2));
    const int w = VertexIndex(fine, i, j);
    ASSERT_EQ(fine.positions[w], p);
    EXPECT_EQ(fine.vertices[w].stuv, adapted.vertices[v].stuv);
    EXPECT_EQ(fine.vertices[w].covered, adapted.vertices[v].covered);
    EXPECT_EQ(fine.vertices[w].single_fragment, adapted.vertices[v].single_fragment);
  }
}

// Independent of the adaptation's own measure: at every fine vertex, the
// adapted interpolation's ray meets the st plane (z = 1) within the tolerance of
// the fine ray, in output pixels of the fine grid's local scale there (central
// differences). The cell's Jacobian, which the adaptation uses, differs from the
// local one by the curvature over a cell: allowed up to 2x.
TEST(AdaptiveCells, InterpolationStaysWithinToleranceOfTheFineRays) {
  const Layout layout = OverlapLayout();
  const calib::Sequence none;
  const RayMesh adapted = BuildMesh(layout, none);
  const RayMesh fine = BuildMesh(Uniform(layout, 2), none);
  const double tolerance = layout.adaptive_cells->tolerance_px;
  double worst = 0;
  for (int j = 1; j < fine.cells_y; ++j) {
    for (int i = 1; i < fine.cells_x; ++i) {
      const int v = VertexIndex(fine, i, j);
      const Eigen::Vector4d ray = fine.vertices[v].stuv;
      Eigen::Matrix2d jacobian;  // d st / d pixel
      jacobian.col(0) = (fine.vertices[VertexIndex(fine, i + 1, j)].stuv -
                         fine.vertices[VertexIndex(fine, i - 1, j)].stuv)
                            .head<2>() /
                        4.0;
      jacobian.col(1) = (fine.vertices[VertexIndex(fine, i, j + 1)].stuv -
                         fine.vertices[VertexIndex(fine, i, j - 1)].stuv)
                            .head<2>() /
                        4.0;
      const Eigen::Vector2d d = (ray - InterpolatedRay(adapted, fine.positions[v])).head<2>();
      worst = std::max(worst, (jacobian.inverse() * d).norm());
    }
  }
  EXPECT_LE(worst, 2 * tolerance);
  // The same field on uniform 32 px cells misses it: the test can fail.
  const RayMesh coarse = BuildMesh(Uniform(layout, 32), none);
  double coarse_worst = 0;
  for (int j = 1; j < fine.cells_y; ++j) {
    for (int i = 1; i < fine.cells_x; ++i) {
      const int v = VertexIndex(fine, i, j);
      const Eigen::Vector4d d4 = fine.vertices[v].stuv - InterpolatedRay(coarse, fine.positions[v]);
      coarse_worst = std::max(coarse_worst, d4.head<2>().norm() / 0.01);
    }
  }
  EXPECT_GT(coarse_worst, 4 * tolerance);
}

TEST(AdaptiveCells, CoverageBordersStayAtTheFineGrid) {
  Layout layout = OverlapLayout();
  layout.width = 300;                                                 // x 256..299 uncovered
  layout.fragments[0].crop = {{0, 0}, {150, 0}, {150, 20}, {0, 63}};  // a slanted bottom edge
  const calib::Sequence none;
  const RayMesh adapted = BuildMesh(layout, none);
  const RayMesh fine = BuildMesh(Uniform(layout, 2), none);
  // Every adapted cell larger than a fine one holds fine vertices of one
  // coverage only (a fine cell itself may straddle a border).
  int mixed = 0;
  for (int J = 0; J < adapted.cells_y; ++J) {
    for (int I = 0; I < adapted.cells_x; ++I) {
      const double w = adapted.column_x[I + 1] - adapted.column_x[I];
      const double h = adapted.row_y[J + 1] - adapted.row_y[J];
      bool uniform = true;
      const bool covered = adapted.vertices[VertexIndex(adapted, I, J)].covered;
      for (size_t v = 0; v < fine.positions.size(); ++v) {
        const Eigen::Vector2d& p = fine.positions[v];
        if (p.x() < adapted.column_x[I] || p.x() > adapted.column_x[I + 1] ||
            p.y() < adapted.row_y[J] || p.y() > adapted.row_y[J + 1]) {
          continue;
        }
        uniform &= fine.vertices[v].covered == covered;
      }
      if (!uniform) {
        ++mixed;
        EXPECT_TRUE(w <= 2 && h <= 2) << "cell " << I << ", " << J << ": " << w << " x " << h;
      }
    }
  }
  EXPECT_GT(mixed, 0);  // the borders are there
  // Where nothing is covered the cells are the largest again.
  EXPECT_EQ(adapted.column_x.back() - adapted.column_x[adapted.cells_x - 1], 299.5 - 287.5);
}

TEST(AdaptiveCells, PlacementUpdatesAdaptAgain) {
  const Layout layout = OverlapLayout();
  const calib::Sequence none;
  MeshBuilder builder(layout, none);
  const Eigen::Affine2d moved = MakePlacement({80, 0});
  builder.SetPlacement(1, moved);
  Layout expected = layout;
  expected.fragments[1].output_from_fragment = moved;
  const RayMesh fresh = BuildMesh(expected, none);
  EXPECT_EQ(builder.mesh().column_x, fresh.column_x);
  EXPECT_EQ(builder.mesh().row_y, fresh.row_y);
  ASSERT_EQ(builder.mesh().vertices.size(), fresh.vertices.size());
  for (size_t v = 0; v < fresh.vertices.size(); ++v) {
    EXPECT_EQ(builder.mesh().vertices[v].stuv, fresh.vertices[v].stuv);
  }
}

TEST(AdaptiveCells, TriangleAtFindsTheContainingTriangleOnAnAdaptedGrid) {
  const RayMesh mesh = BuildMesh(OverlapLayout(), calib::Sequence{});
  ASSERT_EQ(mesh.cell_px, 0);
  for (double y = -0.5; y <= 63.5; y += 0.37) {
    for (double x = -0.5; x <= 255.5; x += 0.53) {
      const int t = TriangleAt(mesh, x, y);
      const Eigen::Vector3d bary = TriangleBarycentricMap(mesh, t) * Eigen::Vector3d(x, y, 1);
      EXPECT_GE(bary.minCoeff(), -1e-12) << x << ", " << y;
      const int i = CellColumnAt(mesh, x), j = CellRowAt(mesh, y);
      EXPECT_LE(mesh.column_x[i], x);
      EXPECT_LE(mesh.row_y[j], y);
      EXPECT_TRUE(x <= mesh.column_x[i + 1] && y <= mesh.row_y[j + 1]);
    }
  }
}

TEST(AdaptiveCells, LayoutFieldsRoundTripAndBadOnesAreOneLineErrors) {
  const nlohmann::json base = {
      {"version", 1},
      {"output", {{"width", 64}, {"height", 32}}},
      {"radiance", {{"builtin", "teapot"}}},
      {"fragments",
       {{{"source",
          {{"camera",
            {{"width", 64},
             {"height", 32},
             {"intrinsics", {{"fx", 50}, {"fy", 50}, {"cx", 32}, {"cy", 16}}},
             {"look_at",
              {{"center", {0, -5, 0}}, {"target", {0, 0, 0}}, {"up", {0, 0, 1}}}}}}}}}}}};
  nlohmann::json auto_cells = base;
  auto_cells["mesh"] = {{"cell_px", "auto"}, {"max_px", 48}, {"tolerance_px", 0.25}};
  const Layout layout = LayoutFromJson(auto_cells, "", "auto.json");
  ASSERT_TRUE(layout.adaptive_cells.has_value());
  EXPECT_EQ(*layout.adaptive_cells, (AdaptiveCellSpec{4, 48, 0.25}));
  const Layout again = LayoutFromJson(LayoutToJson(layout, ""), "", "again.json");
  EXPECT_EQ(again.adaptive_cells, layout.adaptive_cells);

  auto expect_error = [&](const nlohmann::json& mesh, const std::string& field) {
    nlohmann::json bad = base;
    bad["mesh"] = mesh;
    try {
      LayoutFromJson(bad, "", "bad.json");
      ADD_FAILURE() << mesh.dump();
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find("bad.json: " + field), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  };
  expect_error({{"cell_px", "big"}}, "mesh.cell_px");
  expect_error({{"cell_px", 8}, {"min_px", 2}}, "mesh.min_px");
  expect_error({{"cell_px", "auto"}, {"min_px", 8}, {"max_px", 4}}, "mesh.max_px");
  expect_error({{"cell_px", "auto"}, {"tolerance_px", 0}}, "mesh.tolerance_px");
  expect_error({{"cell_px", "auto"}, {"min_px", 0}}, "mesh.min_px");
}

}  // namespace
}  // namespace rayspace::mosaic

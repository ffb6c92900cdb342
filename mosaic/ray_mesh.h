// RayMesh: the image plane of a multiperspective image as a regular triangulated
// grid with one generator ray per vertex (paper sec. 4.1-4.3), and MeshBuilder,
// which attaches rays to the vertices from a layout's placed fragments with the
// ray blending of Algorithm 1.
//
// Grid. Output pixels cover [-0.5, width-0.5] x [-0.5, height-0.5] (centre of
// the top-left pixel at (0,0)). The vertex columns sit at x_i = column_x[i],
// i = 0..nx, ascending from -0.5 to width - 0.5; rows likewise at y_j = row_y[j].
// A uniform grid of cell size c (pixels) has x_i = -0.5 + min(i c, width),
// nx = ceil(width / c) (the last column is clamped to the image edge); an adapted
// grid (mosaic/adaptive_cells.h) keeps a subset of a uniform grid's lines, so its
// cells are rectangles of several sizes, small where the rays curve. Each cell
// [x_i, x_i+1] x [y_j, y_j+1] is split along the diagonal (x_i, y_j)-(x_i+1, y_j+1)
// into triangle 2 (j nx + i) = (v00, v10, v11) (the part with
// (y - y_j)/(y_j+1 - y_j) <= (x - x_i)/(x_i+1 - x_i)) and triangle 2 (j nx + i) + 1
// = (v00, v11, v01). Both have positive signed area in pixel coordinates
// (x right, y down): counter-clockwise in a y-up drawing of the same numbers.
//
// Rays. Every vertex ray is (s,t,u,v) in the mesh's one TwoPlaneFrame; inside a
// triangle a pixel's ray is the affine combination of the three vertex rays at
// the pixel's barycentric coordinates, so every triangle is a GLC and the image is
// C0 along shared edges (both triangles interpolate the same two rays there).
//
// Vertex rays (paper sec. 4.2 and Algorithm 1). A vertex P is covered by fragment
// f if P lies in f's placed crop polygon (closed). r_f(P) is f's ray at the
// fragment pixel placement_f^-1(P) (the exact calib::PixelToRay of that source
// pixel for a source view; the affine combination of the GLC's generators for a
// synthesised GLC fragment). If only f covers P, the vertex takes r_f(P). If
// several fragments cover P, d_f = the distance from P to the part of f not
// overlapped by any other fragment (exact, polygon geometry), w_f = 1 / d_f
// normalised to sum 1 (a fragment with no exclusive part has weight 0; if no
// covering fragment has an exclusive part, the weights are equal), and the
// vertex takes sum_f w_f r_f(P) in (s,t,u,v). For two fragments this is
// w_A = d_B / (d_A + d_B): continuous, 1 on A's exclusive boundary, 1/2 half-way.
//
// Several frames (layout "frames"; a 360-degree turntable has rays all around,
// which no one pair of planes holds): each cell column of the grid is
// interpolated in one of several TwoPlaneFrames, `RayMesh::frames`, chosen by the
// cell centre's x (mosaic/layout.h ColumnFrameSpec). A vertex ray is stored as
// (s,t,u,v) in its vertex frame: the frame of the cell column to its right (the
// last column's for the right edge). A triangle is interpolated, classified and
// checked in its own frame: TriangleVertexRays gives its three vertex rays there,
// converted through the world ray for a seam vertex (one whose left cell is in
// another frame). So the rays at the seam's vertices are the same world rays on
// both sides; along a seam edge the two frames interpolate between the same end
// rays, which agree exactly when the edge's rays lie in one plane and the two
// frames are mirror images across it (or when both triangles are copies of one
// view, which do not interpolate at all); CheckTiling measures how far they
// differ (TilingReport::seams). Algorithm 1 blends in the vertex frame. A GLC
// fragment (three generators) is the GLC of its generators in the frame of each
// vertex. Every vertex ray must be within kMaxRayAngleDeg of the normal of each
// frame that interpolates it.
//
// Incremental updates (sec. 4.2: "each time a transformation is performed, we
// simply recompute ... the ray coordinates for all vertexes ... inside the
// fragment"): MeshBuilder caches each fragment's r_f at the vertices it covers;
// SetPlacement re-evaluates rays of the moved fragment only and re-blends the
// vertices whose set of covering fragments or weights may have changed.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/camera.h"
#include "glc/ray.h"

namespace rayspace::calib {
struct Sequence;
}

namespace rayspace::mosaic {

struct Layout;          // mosaic/layout.h
struct CellAdaptation;  // mosaic/adaptive_cells.h

struct VertexRay {                                 // the generator ray attached to one mesh vertex
  Eigen::Vector4d stuv = Eigen::Vector4d::Zero();  // (s,t,u,v) in RayMesh::frame
  bool covered = false;                            // false: no fragment covers this vertex
  int single_fragment = -1;  // >= 0: exactly one fragment contributes (weight 1)
};

// What a fragment is, as far as rendering needs to know.
struct MeshFragmentInfo {
  std::string name;
  int view_index = -1;   // >= 0: a source view of the sequence (copy path possible)
  calib::Camera camera;  // view_index >= 0: that view's camera
  Eigen::Affine2d output_from_fragment = Eigen::Affine2d::Identity();  // placement
};

struct RayMesh {
  int width = 0, height = 0;               // output image, pixels
  glc::TwoPlaneFrame frame;                // ONE frame for the whole mosaic (C0 along shared edges)
  std::vector<Eigen::Vector2d> positions;  // vertex positions in output pixels
  std::vector<VertexRay> vertices;         // same indexing as positions
  std::vector<std::array<int, 3>> triangles;  // vertex indices, see the file comment
  // Grid: cells_x * cells_y cells, (cells_x + 1) * (cells_y + 1) vertices,
  // row-major, on the grid lines column_x (cells_x + 1 of them) and row_y
  // (cells_y + 1). cell_px > 0: a uniform grid of cell_px pixels (the last
  // row/column may be smaller); 0: an adapted grid (cells of several sizes).
  int cell_px = 0;
  int cells_x = 0, cells_y = 0;
  std::vector<double> column_x, row_y;
  std::vector<MeshFragmentInfo> fragments;  // layout order
  // Several frames (see the file comment): column_frame[i] indexes `frames` for
  // cell column i, and `frame` is frames[0]. Empty: every triangle uses `frame`.
  std::vector<glc::TwoPlaneFrame> frames;
  std::vector<int> column_frame;
};

// Vertex index of grid vertex (i, j), 0 <= i <= cells_x, 0 <= j <= cells_y.
inline int VertexIndex(const RayMesh& mesh, int i, int j) { return j * (mesh.cells_x + 1) + i; }

// An empty grid (all vertices uncovered) of the given size and cell; RAYSPACE_CHECK
// on width, height or cell_px < 1.
RayMesh MakeGrid(int width, int height, int cell_px, const glc::TwoPlaneFrame& frame);
// An empty grid on the given lines (cell_px 0): RAYSPACE_CHECK unless each list
// ascends strictly from -0.5 to width - 0.5 (height - 0.5).
RayMesh MakeGrid(int width, int height, std::vector<double> column_x, std::vector<double> row_y,
                 const glc::TwoPlaneFrame& frame);

// The cell column holding output x (x_i <= x < x_i+1, clamped to 0..cells_x - 1)
// and the cell row holding y. A uniform grid computes it as floor((x + 0.5) / c).
int CellColumnAt(const RayMesh& mesh, double x);
int CellRowAt(const RayMesh& mesh, double y);

// Frames of a mesh (see "Several frames"): frame `index` (mesh.frame for a mesh
// with one frame), the index of triangle `triangle`'s frame, and of vertex
// `vertex`'s (the frame its stuv is in); 0 for a mesh with one frame.
const glc::TwoPlaneFrame& FrameAt(const RayMesh& mesh, int index);
int TriangleFrameIndex(const RayMesh& mesh, int triangle);
int VertexFrameIndex(const RayMesh& mesh, int vertex);
inline const glc::TwoPlaneFrame& TriangleFrame(const RayMesh& mesh, int triangle) {
  return FrameAt(mesh, TriangleFrameIndex(mesh, triangle));
}

// (s,t,u,v) of vertex `vertex`'s ray in frame `frame_index` (its own stuv, or the
// same world ray converted). RAYSPACE_CHECK if it has no coordinates there (the
// builder rejects such meshes).
Eigen::Vector4d VertexRayIn(const RayMesh& mesh, int vertex, int frame_index);

// The three vertex rays of a triangle, columns in vertex order, in frame
// `frame_index` (default: the triangle's own frame, TriangleFrame).
Eigen::Matrix<double, 4, 3> TriangleVertexRays(const RayMesh& mesh, int triangle,
                                               int frame_index = -1);

// The barycentric coordinates of output pixel (x, y) in triangle `triangle`:
// (a0, a1, a2) = B * (x, y, 1), weights of the triangle's vertices in order.
// RAYSPACE_CHECK on a degenerate triangle. Every pixel -> ray map of a triangle
// (TriangleRayMap, the tiler's world-ray and weighted maps, sampling planes) is
// built from it.
Eigen::Matrix3d TriangleBarycentricMap(const RayMesh& mesh, int triangle);

// The affine map of triangle `triangle`: stuv(x, y) = M * (x, y, 1) for output
// pixel (x, y) in TriangleFrame (exact at its three vertices). RAYSPACE_CHECK on a degenerate
// triangle. The tiler steps M.col(0) along scanlines.
Eigen::Matrix<double, 4, 3> TriangleRayMap(const RayMesh& mesh, int triangle);

// The triangle containing output point (x, y) (clamped to the image), per the grid
// rule in the file comment.
int TriangleAt(const RayMesh& mesh, double x, double y);

// The fragment whose source view a triangle can be copied from: all three
// vertices have a single_fragment, f = the first vertex's, a source view, and the
// others' are f or fragments of the same view with exactly the same placement
// (pieces of one view cut around a hole); else -1.
int CopyFragment(const RayMesh& mesh, int triangle);

struct MeshStats {
  int64_t ray_evaluations = 0;     // fragment rays computed at vertices (cached ones not counted)
  int64_t blended_vertices = 0;    // vertices covered by >= 2 fragments (last update)
  int64_t covered_vertices = 0;    // (last update)
  int64_t reblended_vertices = 0;  // vertices re-blended by the last update
};

// Builds a RayMesh from a layout and its sequence. Throws InputError (naming the
// layout file and field) for fragments that reference unknown views, lie entirely
// outside the output image, or produce rays (nearly) parallel to the frame's planes.
class MeshBuilder {
 public:
  MeshBuilder(const Layout& layout, const calib::Sequence& sequence);
  ~MeshBuilder();
  MeshBuilder(MeshBuilder&&) noexcept;
  MeshBuilder& operator=(MeshBuilder&&) noexcept;

  // The mesh: on the layout's uniform grid, or with "cell_px": "auto" the adapted
  // grid (mosaic/adaptive_cells.h) of the uniform grid of cell min_px, which the
  // builder keeps and updates (stats() count its vertices).
  const RayMesh& mesh() const;
  const MeshStats& stats() const;
  // With "cell_px": "auto": what the adaptation did (last update); else null.
  const CellAdaptation* adaptation() const;

  // Moves fragment `index` (layout order) to a new placement (output pixels from
  // fragment pixels) and updates the mesh: rays of that fragment only are
  // re-evaluated; vertices whose blend may change are re-blended (and adapted
  // cells adapted again). Throws
  // InputError for a singular or non-finite placement or a fragment moved
  // entirely outside the image (the mesh is then unchanged).
  void SetPlacement(size_t index, const Eigen::Affine2d& output_from_fragment);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Convenience: MeshBuilder(layout, sequence).mesh().
RayMesh BuildMesh(const Layout& layout, const calib::Sequence& sequence);

}  // namespace rayspace::mosaic

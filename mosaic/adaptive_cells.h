// Adaptive cells: a ray mesh whose cells are large where the ray field is linear
// and small where it curves (the blended seams of Algorithm 1, the borders of
// fragments), so that a layout is modelled with only the triangles it requires.
//
// Input: a uniform fine grid (cell AdaptiveCellSpec::min_px) with its vertex
// rays, as MeshBuilder makes them. Output: a grid on a subset of the fine grid's
// lines (mosaic/ray_mesh.h "Grid"), every vertex ray the fine grid's ray at the
// same point, so the adapted mesh differs from the fine one only inside its
// cells, where its triangles interpolate fewer rays.
//
// Error of a cell. For every fine vertex P on or inside a candidate cell, r(P) is
// its ray and r~(P) the cell's interpolation of its four corner rays (the
// triangle of the cell that holds P, barycentric, in the cell's frame). Their
// difference d = r - r~ in (s,t,u,v) moves where the ray meets a plane at
// fractional depth z of the frame (z = 0 the uv plane at the views, z = 1 the st
// plane at the proxy) by d_z = (1 - z) d_uv + z d_st; expressed in output pixels
// through the cell's own Jacobian J_z = d((1 - z) uv + z st) / d(x, y),
//   e_z(P) = |J_z^-1 d_z|   (output pixels),
// the distance by which the image of that plane is displaced. The cell's error is
// the largest e_z over its fine vertices for z = 1 (the scene plane) and z = 1/2
// (geometry half-way to the views). A cell is accepted when its error is at most
// `tolerance_px`, when all its fine vertices share the corners' coverage (covered
// or not; copied from one fragment or not) and one frame.
//
// Search. The grid starts with lines every max_px (at the fine lines); while a
// cell is rejected, the cell's column interval is halved (at a fine line) when
// its rows are not linear along x or its coverage changes, its row interval when
// its columns are not linear along y, else the longer of the two. Lines are
// shared by a whole column (row) of cells: the cells stay rectangles, two
// triangles each, so everything that walks a grid walks an adapted one. A cell of
// one fine cell is always accepted, so the search ends, at worst at the fine grid.
#pragma once

#include "mosaic/layout.h"
#include "mosaic/ray_mesh.h"

namespace rayspace::mosaic {

struct CellAdaptation {
  int fine_cell_px = 0;
  int fine_cells = 0;                    // cells of the fine grid
  int cells = 0;                         // cells of the adapted grid
  int columns = 0, rows = 0;             // its cell columns and rows
  int min_cell_px = 0, max_cell_px = 0;  // its narrowest and widest cell side
  double max_error_px = 0;               // the largest accepted cell error (see the file comment)
  double tolerance_px = 0;
};

// The adapted grid of `fine` (a uniform grid, cell_px == spec.min_px, with its
// rays). RAYSPACE_CHECK on a non-uniform `fine` or an invalid spec (the layout's
// validation rejects those as input errors).
RayMesh AdaptCells(const RayMesh& fine, const AdaptiveCellSpec& spec,
                   CellAdaptation* adaptation = nullptr);

}  // namespace rayspace::mosaic

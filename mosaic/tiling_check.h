// Tiling check (paper sec. 4.1, Table 2). The layout map (Figure 10) that shows
// its result is drawn by mosaic/io/layout_map.h.
//
// Every covered triangle of a RayMesh (all three vertices covered) is a GLC in
// its frame (TriangleFrame: the mesh's one frame, or its column's), with the
// three vertex rays as generators; it is
// classified with glc::Classify. Two covered triangles that share an edge
// represent two GLCs sharing two rays; Table 2 (glc::MayShareEdge) says which
// type pairs can do that while keeping the image C0 continuous. Pairs it forbids
// are violations, reported with both triangle ids, their types and the pixel
// position of the shared edge's midpoint.
//
// Edges are matched by their endpoints' output positions (to 1/1024 px), not
// only by vertex indices, so a mesh that duplicates a vertex with a different
// ray at the same position (a tear: the image is not C0 there) is caught: the
// edge is counted in `torn_edges` and its two triangles are checked like any
// other pair (two different pinholes across a tear are a violation). With exact
// shared rays Table 2 cannot be violated geometrically (two shared rays fix
// their relation: parallel, intersecting or skew); on a proper mesh a violation
// means the classification of neighbours disagrees near a type boundary.
//
// Same-type pairs. Table 2 forbids two *different* pinholes (or orthographic
// cameras) from sharing an edge, but two triangles of one camera are one GLC cut
// in two: a pinhole pair is allowed iff the centres agree (within 1e-6 of the
// frame scale, max(spacing, centre distance from the frame origin)), an
// orthographic pair iff the directions agree (1e-6 rad), an EPI pair iff all
// their rays lie in one plane (1e-6 of the frame scale; Table 2's EPI extension
// forbids two *different* EPIs: two triangles sharing two exact rays always lie
// in one plane, so only a tear can separate them). Every other pair is decided by
// glc::MayShareEdge.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "glc/classify.h"

namespace rayspace::mosaic {

struct RayMesh;  // mosaic/ray_mesh.h

inline constexpr int kGlcTypeCount = 8;  // glc::GlcType values
// Index of a type into TilingReport::counts.
inline int TypeIndex(glc::GlcType type) { return static_cast<int>(type); }

struct TilingViolation {
  int triangle_a = -1, triangle_b = -1;  // indices into RayMesh::triangles
  glc::GlcType type_a{}, type_b{};
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // midpoint of the shared edge (output pixels)
};

// A triangle and how clearly its type was decided (glc::ClassificationMargin).
struct TriangleMargin {
  int triangle = -1;  // index into RayMesh::triangles
  glc::GlcType type{};
  double margin = 0;                                // >= 1; near 1: on a type boundary
  std::string_view decision;                        // the closest decision (the boundary)
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // centroid (output pixels)
};

// Seams of a mesh over several frames (mosaic/ray_mesh.h "Several frames"): the
// shared edges whose two triangles are interpolated in different frames, and how
// far the two interpolations of each edge's midpoint ray are apart (the angle
// between their directions and the distance between the two lines, world units;
// 0 when the seam is exact).
struct SeamReport {
  int64_t edges = 0;
  double max_angle_deg = 0;
  double max_line_distance = 0;
};

// How many triangles TilingReport::nearest_boundary lists.
inline constexpr size_t kNearestBoundaryCount = 10;

struct TilingReport {
  // Per triangle (same indexing as RayMesh::triangles): its type, or none for an
  // uncovered triangle (some vertex not covered).
  std::vector<std::optional<glc::GlcType>> types;
  std::array<int64_t, kGlcTypeCount> counts{};  // covered triangles per type (index = enum value)
  int64_t covered_triangles = 0;
  int64_t uncovered_triangles = 0;
  std::vector<int> unclassified;  // covered triangles that are no GLC (collinear rays)
  int64_t checked_edges = 0;      // shared edges between classified triangles
  int64_t torn_edges = 0;         // shared edges whose end rays differ (not C0)
  std::vector<TilingViolation> violations;
  SeamReport seams;  // several frames only
  // Per triangle: glc::ClassificationMargin of its classification (infinity for
  // uncovered or unclassified triangles).
  std::vector<double> margins;
  // Per type (index = enum value): the triangle with the smallest margin, if any.
  std::array<std::optional<TriangleMargin>, kGlcTypeCount> min_margin;
  // The kNearestBoundaryCount triangles with the smallest margins, ascending
  // (ties by triangle index).
  std::vector<TriangleMargin> nearest_boundary;
};

// Classifies every covered triangle and checks every shared edge (see the file
// comment). Parallel over triangles (TBB); the report does not depend on the
// thread count (violations sorted by (triangle_a, triangle_b), triangle_a <
// triangle_b). RAYSPACE_CHECK on a malformed mesh (vertex index out of range,
// positions/vertices sizes differ).
TilingReport CheckTiling(const RayMesh& mesh);

}  // namespace rayspace::mosaic

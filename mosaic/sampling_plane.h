// Sampling planes (paper section 5): which ray each pixel of a GLC triangle gets.
//
// A GLC fixes a set of rays, not how they spread over the image. The tiler's
// default spreads them uniformly in (s,t,u,v): a pixel with barycentric
// coordinates (a0, a1, a2) in its image triangle takes sum_i a_i r_i. Section 5
// instead spreads them uniformly on a *sampling plane*: vertex i's ray meets its
// sampling plane at frame depth z_i (frame coordinates, see glc/ray.h), and the
// pixel takes the ray whose weights are proportional to a_i (z_i - c_i):
//
//   r(pixel) = sum_i a_i w_i r_i / sum_i a_i w_i,   w_i = z_i - c_i > 0.
//
// c_i is the frame depth of vertex i's centre of projection (CentreDepths: where
// its ray meets its neighbours'; z_ref, the mean depth of the views' centres,
// where they do not meet). For a pinhole triangle this is exactly uniform
// sampling of the plane through the three points r_i(z_i): the homography of
// Figure 7(a). The weights depend only on a
// triangle's own vertices, so two triangles still produce the same rays along a
// shared edge (C0 is kept), and every triangle's rays stay in its GLC.
//
// Planes close to the scene remove projective distortion: the local
// scene-to-image scale becomes uniform inside each triangle. FitSamplingDepths
// fits the z_i to the scene's depth at the vertices (from a 3D model or a light
// field's depth, through RadianceSource::Sample) with Ceres: a robust (Huber)
// relative-depth term per vertex and a smoothness term between neighbours. It
// fits only as many parameters as the scene needs: one plane for the whole image
// if one plane explains the depth to `tolerance`, else a coarse bilinear grid of
// depths, else one depth per vertex. MeasureDistortion reports the spread of the
// local scale before and after, so the improvement is measured, not asserted.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mosaic/ray_mesh.h"
#include "scene/radiance.h"

namespace rayspace::calib {
struct Sequence;
}

namespace rayspace::mosaic {

// Per-vertex sampling weights w_i (same indexing as RayMesh::vertices); empty
// means uniform (the affine default).
using SamplingWeights = std::vector<double>;

// The pixel-to-ray map of one triangle under `weights`: the ray at output pixel
// q = (x, y) is (numerator * (x, y, 1)) / (denominator . (x, y, 1)). Both are
// affine in the pixel, so the tiler steps them incrementally along a scanline.
// With empty weights the denominator is (0, 0, 1) and this is TriangleRayMap.
struct TriangleSamplingMap {
  Eigen::Matrix<double, 4, 3> numerator;
  Eigen::RowVector3d denominator;
};
TriangleSamplingMap MakeTriangleSamplingMap(const RayMesh& mesh, const SamplingWeights& weights,
                                            int triangle);

// The ray (s,t,u,v) of output pixel `pixel` inside `triangle` under `weights`.
Eigen::Vector4d SampledRay(const RayMesh& mesh, const SamplingWeights& weights, int triangle,
                           const Eigen::Vector2d& pixel);

enum class SamplingModel { kSinglePlane, kCoarseGrid, kPerVertex };
std::string_view ToString(SamplingModel model);  // "single_plane", "coarse_grid", "per_vertex"

struct SamplingOptions {
  // Frame depth of the centres of projection; none: ReferenceDepth of the sequence.
  std::optional<double> reference_z;
  // A model is accepted when the relative depth error |z_i - z*_i| / (z*_i - z_ref)
  // over the vertices with a scene depth is at most `tolerance` at the median and
  // at most `tolerance_p90` at the 90th percentile (so that a plane that explains
  // half the image well and misses the rest is not accepted), and Ceres reports a
  // usable solution (Solver::Summary::IsSolutionUsable).
  double tolerance = 0.02;
  double tolerance_p90 = 0.1;
  double huber_delta = 0.05;  // relative depth error where the loss turns linear
  double smoothness = 0.1;    // weight of neighbour differences (relative depth units)
  int coarse_cells = 4;       // coarse grid: cells along the longer image side
  std::optional<SamplingModel> force_model;  // skip the selection
  // Ceres threads. Callers keep 1: Ceres's multi-threaded evaluation sums the
  // per-thread costs and gradients in scheduling order, so the fitted depths
  // (and the image) could change in the last bits with the thread count; the
  // fits are small (3 to a few thousand parameters, milliseconds to a second).
  int threads = 1;
};

struct SamplingFit {
  SamplingModel model = SamplingModel::kSinglePlane;
  int parameters = 0;  // depths fitted by the chosen model
  double reference_z = 0;
  double median_relative_error = 0;  // of the chosen model (see tolerance)
  double p90_relative_error = 0;     // of the chosen model (see tolerance_p90)
  // The chosen model met the tolerances (or was forced). When no model does, the
  // usable one with the smallest 90th-percentile error is chosen and this is false.
  bool within_tolerance = true;
  std::vector<double> depths;         // z_i per vertex (frame coordinates)
  std::vector<double> centre_depths;  // c_i per vertex (CentreDepths)
  SamplingWeights weights;            // w_i = z_i - c_i per vertex
  // What each model tried reached, in order (single plane first).
  struct Trial {
    SamplingModel model;
    int parameters;
    double median_relative_error;  // NaN when the solution is not usable
    double p90_relative_error;     // NaN when the solution is not usable
    bool usable = true;            // Solver::Summary::IsSolutionUsable
    std::string solver_message;    // Solver::Summary::message
  };
  std::vector<Trial> trials;
  int vertices_with_depth = 0;
};

// Frame depth (glc::FrameFromWorld z) of the scene at every covered vertex: the
// vertex ray traced or looked up in `depth_source` (RaySample::depth). None where
// the source reports a miss (alpha 0) or the vertex is uncovered.
std::vector<std::optional<double>> VertexSceneDepths(const RayMesh& mesh,
                                                     const scene::RadianceSource& depth_source);

// Mean frame depth of the camera centres of the source views the mesh's fragments
// show (each view once), or of the whole sequence if no fragment shows a view (the
// usual z_ref).
double ReferenceDepth(const RayMesh& mesh, const calib::Sequence& sequence);

// Frame depth c_i where vertex i's ray passes closest to the rays of its grid
// neighbours (left, right, up, down; those parallel to it left out; a vertex of
// one fragment counts only neighbours of the same fragment and takes the median, a
// blended vertex takes the nearest meeting, since its neighbours across the seam
// come from other views and meet near the scene), reference_z where none
// qualifies or the vertex is uncovered. For the rays of one pinhole this is the
// depth of its centre of projection exactly, so that w_i = z_i - c_i is the
// homography of Figure 7(a) whichever view a fragment shows (the views of a
// turntable sit at different depths of the frame); for a cross-slit or pushbroom
// fragment it lies between or on its slits.
std::vector<double> CentreDepths(const RayMesh& mesh, double reference_z);

// Fits sampling depths to `scene_depths` (VertexSceneDepths). Throws InputError
// if no vertex has a scene depth in front of z_ref, std::runtime_error (naming
// Ceres's message) if no model has a usable solution (or a forced one has none).
SamplingFit FitSamplingDepths(const RayMesh& mesh,
                              std::span<const std::optional<double>> scene_depths,
                              double reference_z, const SamplingOptions& options);

// Local scene-to-image scale (metres of scene per pixel, sqrt of the Jacobian
// determinant of pixel -> scene point on the plane through the triangle's three
// scene points), sampled at 6 interior points of every covered triangle whose
// vertices all have a scene depth.
struct DistortionStats {
  int triangles = 0;
  double within_triangle_mean = 0;  // mean over triangles of max/min scale - 1
  double within_triangle_max = 0;   // max over triangles of max/min scale - 1
  // Mean over triangles of log(max/min scale): the same spread, but a few triangles
  // whose three scene points lie on different surfaces (a silhouette, where the
  // plane through them is grazing and the ratio can reach 100) do not outweigh the
  // rest.
  double within_triangle_log_mean = 0;
  double log_scale_stddev = 0;  // spread of log(scale) over all samples
};
// Gives the vertices of the triangles marked in `uniform` (one flag per triangle)
// one weight per connected group (triangles joined by a shared vertex): the mean
// of their weights over the group. Every marked triangle then has three equal
// weights, so its rays are the affine ones (TriangleRayMap), and a triangle beside
// the group shares those vertex weights (C0 is kept: a ray on an edge depends on
// its two end vertices only). Returns the number of vertices it set; does nothing
// to empty weights.
int UniformOverTriangles(const RayMesh& mesh, const std::vector<bool>& uniform,
                         SamplingWeights* weights);

// Copied triangles (CopyFragment >= 0) show their source view's own pixels: the
// tiler copies them whatever the weights, so weights there would only make the
// rays of the copy disagree with the pixels shown. UniformOverTriangles over the
// copied triangles: copied triangles keep the affine rays, and the ray-looked-up
// triangles beside them share those vertex weights.
int UniformOverCopies(const RayMesh& mesh, SamplingWeights* weights);

// The triangles the tiler looks up by ray (all three vertices covered and, with
// `copy_path`, CopyFragment < 0), grouped into connected regions (by shared
// vertices) of one source each: the triangles whose three vertices take only
// fragment f's rays (a camera fragment, a strip) are apart from those that blend
// fragments, so that a fragment's interior and the seams beside it are decided
// separately. In the order of their first triangle; each region's triangle indices
// ascending.
std::vector<std::vector<int>> RayLookupRegions(const RayMesh& mesh, bool copy_path);

struct RegionSampling {
  std::vector<int> triangles;  // RayLookupRegions
  Eigen::AlignedBox2d bounds;  // of its vertices, output pixels
  int measured_triangles = 0;  // with a scene depth at all three vertices
  // Mean within-triangle distortion (DistortionStats: ratio and log ratio) over its
  // measured triangles, with uniform sampling everywhere (before), with the fitted
  // weights when last measured (fitted; 0 if never), and with the weights rendered
  // with (after: fitted if applied, else before).
  double within_triangle_mean_before = 0, within_triangle_mean_fitted = 0,
         within_triangle_mean_after = 0;
  double within_triangle_log_mean_before = 0, within_triangle_log_mean_fitted = 0,
         within_triangle_log_mean_after = 0;
  bool applied = false;  // keeps the fitted weights
};
struct RegionalSampling {
  // The weights to render with; empty (uniform) when no region is applied.
  SamplingWeights weights;
  std::vector<RegionSampling> regions;
  int applied_regions = 0;
  int uniform_vertices = 0;  // vertices given a group's weight (UniformOverTriangles)
};

// Paper sec. 5 applied only where it helps: keeps the fitted weights in the
// ray-looked-up regions (RayLookupRegions) whose mean within-triangle log
// distortion (within_triangle_log_mean) they reduce, and gives the copied
// triangles (with `copy_path`) and the other regions uniform weights
// (UniformOverTriangles). An applied region's weights are scaled by one factor (the
// ratios inside its triangles are kept) so that its vertices meet the uniform
// group beside it as well as one factor can. A region's border vertices take the
// group weight, which changes when a region beside the group turns uniform, so the
// regions are measured again until none turns (regions only ever turn off: at most
// regions + 1 rounds); every region left applied has within_triangle_log_mean_after
// < ..._before under the returned weights. A region none of whose triangles can be
// measured stays uniform. C0 holds for any per-vertex weights, and so for these.
RegionalSampling ApplyWhereTheyHelp(const RayMesh& mesh, const SamplingWeights& fitted,
                                    std::span<const std::optional<double>> scene_depths,
                                    bool copy_path);

DistortionStats MeasureDistortion(const RayMesh& mesh, const SamplingWeights& weights,
                                  std::span<const std::optional<double>> scene_depths);

}  // namespace rayspace::mosaic

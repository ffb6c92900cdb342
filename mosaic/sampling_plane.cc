#include "mosaic/sampling_plane.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Dense>

#include "base/error.h"
#include "calib/camera.h"
#include "calib/sequence.h"
#include "glc/ray.h"

namespace rayspace::mosaic {
namespace {

// Frame-coordinate point of 2PP ray `stuv` at frame depth z.
template <typename T>
Eigen::Matrix<T, 3, 1> PointAtDepth(const Eigen::Vector4d& stuv, const T& z) {
  return {T(stuv[2]) + z * T(stuv[0] - stuv[2]), T(stuv[3]) + z * T(stuv[1] - stuv[3]), z};
}

// --- Ceres cost functors (residuals are relative depth errors, dimensionless) ---

// Single plane z = a x + b y + c (frame coordinates): the depth where vertex ray
// (s,t,u,v) meets it, z = (c + a u + b v) / (1 - a (s-u) - b (t-v)), against the
// scene depth z*, divided by the depth scale (z* - z_ref).
struct PlaneDepthResidual {
  template <typename T>
  bool operator()(const T* plane, T* residual) const {
    const T denominator = T(1) - plane[0] * T(stuv[0] - stuv[2]) - plane[1] * T(stuv[1] - stuv[3]);
    const T z = (plane[2] + plane[0] * T(stuv[2]) + plane[1] * T(stuv[3])) / denominator;
    residual[0] = (z - T(scene_z)) / T(scale);
    return true;
  }
  static ceres::CostFunction* Create(const Eigen::Vector4d& stuv, double scene_z, double scale) {
    return new ceres::AutoDiffCostFunction<PlaneDepthResidual, 1, 3>(
        new PlaneDepthResidual{stuv, scene_z, scale});
  }
  Eigen::Vector4d stuv;
  double scene_z;
  double scale;
};

// Bilinear grid: z = sum_k b_k c_k over the 4 control depths around the vertex.
struct BilinearDepthResidual {
  template <typename T>
  bool operator()(const T* c0, const T* c1, const T* c2, const T* c3, T* residual) const {
    const T z = T(b[0]) * c0[0] + T(b[1]) * c1[0] + T(b[2]) * c2[0] + T(b[3]) * c3[0];
    residual[0] = (z - T(scene_z)) / T(scale);
    return true;
  }
  static ceres::CostFunction* Create(const std::array<double, 4>& b, double scene_z, double scale) {
    return new ceres::AutoDiffCostFunction<BilinearDepthResidual, 1, 1, 1, 1, 1>(
        new BilinearDepthResidual{b, scene_z, scale});
  }
  std::array<double, 4> b;
  double scene_z;
  double scale;
};

// One depth parameter against a target: the per-vertex data term and the weak
// prior that keeps vertices without scene depth well posed.
struct DepthResidual {
  template <typename T>
  bool operator()(const T* z, T* residual) const {
    residual[0] = T(weight) * (z[0] - T(target)) / T(scale);
    return true;
  }
  static ceres::CostFunction* Create(double target, double scale, double weight) {
    return new ceres::AutoDiffCostFunction<DepthResidual, 1, 1>(
        new DepthResidual{target, scale, weight});
  }
  double target;
  double scale;
  double weight;
};

// Neighbour difference, relative to the median depth scale.
struct SmoothnessResidual {
  template <typename T>
  bool operator()(const T* za, const T* zb, T* residual) const {
    residual[0] = T(weight) * (za[0] - zb[0]) / T(scale);
    return true;
  }
  static ceres::CostFunction* Create(double scale, double weight) {
    return new ceres::AutoDiffCostFunction<SmoothnessResidual, 1, 1, 1>(
        new SmoothnessResidual{scale, weight});
  }
  double scale;
  double weight;
};

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// The value at fraction `p` of the sorted values (index floor(p (n - 1))).
double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  const auto at = values.begin() + static_cast<std::ptrdiff_t>(p * double(values.size() - 1));
  std::nth_element(values.begin(), at, values.end());
  return *at;
}

// The depths a fit reached and whether Ceres calls them usable.
struct Solved {
  std::vector<double> depths;
  bool usable = true;
  std::string message;
};

Solved Result(std::vector<double> depths, const ceres::Solver::Summary& summary) {
  return {std::move(depths), summary.IsSolutionUsable(), summary.message};
}

ceres::Solver::Options SolverOptions(const SamplingOptions& options, bool sparse) {
  ceres::Solver::Options solver;
  solver.max_num_iterations = 50;
  solver.num_threads = std::max(1, options.threads);
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  if (sparse) {
    solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
      solver.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    } else {
      solver.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
    }
  } else {
    solver.linear_solver_type = ceres::DENSE_QR;
  }
  return solver;
}

// What the fits share: the vertices with data and their depth scales.
struct FitData {
  const RayMesh& mesh;
  std::span<const std::optional<double>> scene_depths;
  double reference_z;
  double min_gap;       // sampling depths stay this far beyond z_ref
  double median_scale;  // median of z* - z_ref
  std::vector<int> data_vertices;

  double Scale(int vertex) const {
    return std::max(*scene_depths[static_cast<size_t>(vertex)] - reference_z, min_gap);
  }
  std::vector<double> RelativeErrors(const std::vector<double>& depths) const {
    std::vector<double> errors;
    errors.reserve(data_vertices.size());
    for (const int v : data_vertices) {
      errors.push_back(
          std::abs(depths[static_cast<size_t>(v)] - *scene_depths[static_cast<size_t>(v)]) /
          Scale(v));
    }
    return errors;
  }
};

Solved FitSinglePlane(const FitData& data, const SamplingOptions& options) {
  std::vector<double> scene_z;
  for (const int v : data.data_vertices)
    scene_z.push_back(*data.scene_depths[static_cast<size_t>(v)]);
  std::array<double, 3> plane = {0.0, 0.0, Median(scene_z)};
  ceres::Problem problem;
  for (const int v : data.data_vertices) {
    problem.AddResidualBlock(
        PlaneDepthResidual::Create(data.mesh.vertices[static_cast<size_t>(v)].stuv,
                                   *data.scene_depths[static_cast<size_t>(v)], data.Scale(v)),
        new ceres::HuberLoss(options.huber_delta), plane.data());
  }
  ceres::Solver::Summary summary;
  ceres::Solve(SolverOptions(options, false), &problem, &summary);

  std::vector<double> depths(data.mesh.vertices.size(), plane[2]);
  for (size_t v = 0; v < depths.size(); ++v) {
    const Eigen::Vector4d& r = data.mesh.vertices[v].stuv;
    const double denominator = 1 - plane[0] * (r[0] - r[2]) - plane[1] * (r[1] - r[3]);
    const double z = (plane[2] + plane[0] * r[2] + plane[1] * r[3]) / denominator;
    // A plane nearly containing a ray gives no usable depth there: fall back to c.
    depths[v] = std::isfinite(z) && std::abs(denominator) > 1e-6 ? z : plane[2];
    depths[v] = std::max(depths[v], data.reference_z + data.min_gap);
  }
  return Result(std::move(depths), summary);
}

// The coarse grid's cells across and down: options.coarse_cells along the longer
// image side, as many of about that size along the other.
std::pair<int, int> CoarseGridCells(const RayMesh& mesh, const SamplingOptions& options) {
  const int long_side = std::max(mesh.width, mesh.height);
  const int cells_long = std::max(1, options.coarse_cells);
  return {std::max(1, static_cast<int>(std::lround(cells_long * double(mesh.width) / long_side))),
          std::max(1, static_cast<int>(std::lround(cells_long * double(mesh.height) / long_side)))};
}

Solved FitCoarseGrid(const FitData& data, const std::vector<double>& start,
                     const SamplingOptions& options) {
  const RayMesh& mesh = data.mesh;
  // Plain ints, not a structured binding: the lambdas below capture them, which
  // clang 14 (scripts/sanitize.sh) does not allow for structured bindings.
  const std::pair<int, int> cells = CoarseGridCells(mesh, options);
  const int gx = cells.first, gy = cells.second;
  const double cell_w = mesh.width / double(gx), cell_h = mesh.height / double(gy);
  const double start_depth = Median(start);
  std::vector<double> controls(static_cast<size_t>((gx + 1) * (gy + 1)), start_depth);
  auto control = [&](int i, int j) { return &controls[static_cast<size_t>(j * (gx + 1) + i)]; };

  struct Cell {
    int i, j;
    std::array<double, 4> b;  // weights of (i,j), (i+1,j), (i,j+1), (i+1,j+1)
  };
  auto cell_of = [&](const Eigen::Vector2d& p) {
    const double fx = std::clamp((p.x() + 0.5) / cell_w, 0.0, double(gx));
    const double fy = std::clamp((p.y() + 0.5) / cell_h, 0.0, double(gy));
    const int i = std::min(static_cast<int>(fx), gx - 1),
              j = std::min(static_cast<int>(fy), gy - 1);
    const double dx = fx - i, dy = fy - j;
    return Cell{i, j, {(1 - dx) * (1 - dy), dx * (1 - dy), (1 - dx) * dy, dx * dy}};
  };

  ceres::Problem problem;
  for (const int v : data.data_vertices) {
    const Cell c = cell_of(mesh.positions[static_cast<size_t>(v)]);
    problem.AddResidualBlock(BilinearDepthResidual::Create(
                                 c.b, *data.scene_depths[static_cast<size_t>(v)], data.Scale(v)),
                             new ceres::HuberLoss(options.huber_delta), control(c.i, c.j),
                             control(c.i + 1, c.j), control(c.i, c.j + 1),
                             control(c.i + 1, c.j + 1));
  }
  for (int j = 0; j <= gy; ++j) {
    for (int i = 0; i <= gx; ++i) {
      problem.AddResidualBlock(DepthResidual::Create(start_depth, data.median_scale, 1e-3), nullptr,
                               control(i, j));
      if (i < gx) {
        problem.AddResidualBlock(SmoothnessResidual::Create(data.median_scale, options.smoothness),
                                 nullptr, control(i, j), control(i + 1, j));
      }
      if (j < gy) {
        problem.AddResidualBlock(SmoothnessResidual::Create(data.median_scale, options.smoothness),
                                 nullptr, control(i, j), control(i, j + 1));
      }
      problem.SetParameterLowerBound(control(i, j), 0, data.reference_z + data.min_gap);
    }
  }
  ceres::Solver::Summary summary;
  ceres::Solve(SolverOptions(options, false), &problem, &summary);

  std::vector<double> depths(mesh.vertices.size());
  for (size_t v = 0; v < depths.size(); ++v) {
    const Cell c = cell_of(mesh.positions[v]);
    depths[v] = c.b[0] * *control(c.i, c.j) + c.b[1] * *control(c.i + 1, c.j) +
                c.b[2] * *control(c.i, c.j + 1) + c.b[3] * *control(c.i + 1, c.j + 1);
  }
  return Result(std::move(depths), summary);
}

Solved FitPerVertex(const FitData& data, const std::vector<double>& start,
                    const SamplingOptions& options) {
  const RayMesh& mesh = data.mesh;
  std::vector<double> depths = start;
  ceres::Problem problem;
  for (size_t v = 0; v < depths.size(); ++v) {
    if (!mesh.vertices[v].covered) continue;
    const auto& scene_z = data.scene_depths[v];
    if (scene_z) {
      problem.AddResidualBlock(
          DepthResidual::Create(*scene_z, data.Scale(static_cast<int>(v)), 1.0),
          new ceres::HuberLoss(options.huber_delta), &depths[v]);
    }
    problem.AddResidualBlock(DepthResidual::Create(start[v], data.median_scale, 1e-3), nullptr,
                             &depths[v]);
    problem.SetParameterLowerBound(&depths[v], 0, data.reference_z + data.min_gap);
  }
  // Smoothness along the grid edges between covered vertices.
  for (int j = 0; j <= mesh.cells_y; ++j) {
    for (int i = 0; i <= mesh.cells_x; ++i) {
      const int a = VertexIndex(mesh, i, j);
      if (!mesh.vertices[static_cast<size_t>(a)].covered) continue;
      for (const auto& [di, dj] : {std::pair{1, 0}, std::pair{0, 1}}) {
        if (i + di > mesh.cells_x || j + dj > mesh.cells_y) continue;
        const int b = VertexIndex(mesh, i + di, j + dj);
        if (!mesh.vertices[static_cast<size_t>(b)].covered) continue;
        problem.AddResidualBlock(SmoothnessResidual::Create(data.median_scale, options.smoothness),
                                 nullptr, &depths[static_cast<size_t>(a)],
                                 &depths[static_cast<size_t>(b)]);
      }
    }
  }
  ceres::Solver::Summary summary;
  ceres::Solve(SolverOptions(options, true), &problem, &summary);
  return Result(std::move(depths), summary);
}

// Sampling depths are frame depths of the mesh's one frame.
void RequireOneFrame(const RayMesh& mesh) {
  if (!mesh.frames.empty()) {
    throw InputError(
        "sampling planes: not available for a layout over several frames (\"frames\"); render "
        "it without --sampling-planes");
  }
}

int CoarseGridParameters(const RayMesh& mesh, const SamplingOptions& options) {
  const auto [gx, gy] = CoarseGridCells(mesh, options);
  return (gx + 1) * (gy + 1);
}

}  // namespace

std::string_view ToString(SamplingModel model) {
  switch (model) {
    case SamplingModel::kSinglePlane:
      return "single_plane";
    case SamplingModel::kCoarseGrid:
      return "coarse_grid";
    case SamplingModel::kPerVertex:
      return "per_vertex";
  }
  return "unknown";
}

TriangleSamplingMap MakeTriangleSamplingMap(const RayMesh& mesh, const SamplingWeights& weights,
                                            int triangle) {
  const Eigen::Matrix3d barycentric = TriangleBarycentricMap(mesh, triangle);
  const auto& tri = mesh.triangles[static_cast<size_t>(triangle)];
  Eigen::Matrix<double, 4, 3> rays;
  Eigen::Vector3d w = Eigen::Vector3d::Ones();
  for (int i = 0; i < 3; ++i) {
    const auto vertex = static_cast<size_t>(tri[static_cast<size_t>(i)]);
    rays.col(i) = mesh.vertices[vertex].stuv;
    if (!weights.empty()) w[i] = weights[vertex];
  }
  TriangleSamplingMap map;
  map.numerator = rays * w.asDiagonal() * barycentric;
  map.denominator = w.transpose() * barycentric;
  return map;
}

Eigen::Vector4d SampledRay(const RayMesh& mesh, const SamplingWeights& weights, int triangle,
                           const Eigen::Vector2d& pixel) {
  const TriangleSamplingMap map = MakeTriangleSamplingMap(mesh, weights, triangle);
  const Eigen::Vector3d q(pixel.x(), pixel.y(), 1.0);
  return map.numerator * q / map.denominator.dot(q);
}

std::vector<std::optional<double>> VertexSceneDepths(const RayMesh& mesh,
                                                     const scene::RadianceSource& depth_source) {
  RequireOneFrame(mesh);
  std::vector<glc::Ray> rays;
  std::vector<size_t> which;
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (!mesh.vertices[v].covered) continue;
    rays.push_back(glc::FromTwoPlane(mesh.frame, mesh.vertices[v].stuv));
    which.push_back(v);
  }
  std::vector<scene::RaySample> samples(rays.size());
  depth_source.Sample(rays, samples);
  std::vector<std::optional<double>> depths(mesh.vertices.size());
  for (size_t k = 0; k < rays.size(); ++k) {
    if (samples[k].alpha <= 0 || !(samples[k].depth > 0)) continue;
    const Eigen::Vector3d hit = rays[k].origin + double(samples[k].depth) * rays[k].direction;
    depths[which[k]] = glc::FrameFromWorld(mesh.frame, hit).z();
  }
  return depths;
}

double ReferenceDepth(const RayMesh& mesh, const calib::Sequence& sequence) {
  RequireOneFrame(mesh);
  RAYSPACE_CHECK(!sequence.views.empty(), "ReferenceDepth of an empty sequence");
  // The views the fragments show, each once (a turntable's views circle the object:
  // the mean over all of them is its centre, not where the rays come from).
  std::vector<int> shown;
  double sum = 0;
  for (const MeshFragmentInfo& fragment : mesh.fragments) {
    if (fragment.view_index < 0 ||
        std::find(shown.begin(), shown.end(), fragment.view_index) != shown.end()) {
      continue;
    }
    shown.push_back(fragment.view_index);
    sum += glc::FrameFromWorld(mesh.frame, calib::CameraCenter(fragment.camera)).z();
  }
  if (!shown.empty()) return sum / static_cast<double>(shown.size());
  for (const calib::View& view : sequence.views) {
    sum += glc::FrameFromWorld(mesh.frame, calib::CameraCenter(view.camera)).z();
  }
  return sum / static_cast<double>(sequence.views.size());
}

std::vector<double> CentreDepths(const RayMesh& mesh, double reference_z) {
  RequireOneFrame(mesh);
  std::vector<double> centres(mesh.vertices.size(), reference_z);
  for (int j = 0; j <= mesh.cells_y; ++j) {
    for (int i = 0; i <= mesh.cells_x; ++i) {
      const auto v = static_cast<size_t>(VertexIndex(mesh, i, j));
      if (!mesh.vertices[v].covered) continue;
      const Eigen::Vector4d& r = mesh.vertices[v].stuv;
      std::vector<double> meets;
      for (const auto& [di, dj] :
           {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
        if (i + di < 0 || i + di > mesh.cells_x || j + dj < 0 || j + dj > mesh.cells_y) continue;
        const auto n = static_cast<size_t>(VertexIndex(mesh, i + di, j + dj));
        if (!mesh.vertices[n].covered) continue;
        // A vertex of one fragment meets that fragment's rays (a pinhole's centre),
        // not those of a blend beside it.
        const int own = mesh.vertices[v].single_fragment;
        if (own >= 0 && mesh.vertices[n].single_fragment != own) continue;
        // The rays' points at depth z differ by du + z dd; closest at z = -du.dd / |dd|^2.
        const Eigen::Vector4d& q = mesh.vertices[n].stuv;
        const Eigen::Vector2d du(q[2] - r[2], q[3] - r[3]);
        const Eigen::Vector2d dd(q[0] - q[2] - (r[0] - r[2]), q[1] - q[3] - (r[1] - r[3]));
        // Reason: (nearly) parallel neighbours, e.g. along a pushbroom's flight
        // line, meet nowhere; 1e-9 of the offset is far below any camera's angle
        // between neighbouring vertex rays.
        if (!(dd.norm() > 1e-9 * std::max(1.0, du.norm()))) continue;
        meets.push_back(-du.dot(dd) / dd.squaredNorm());
      }
      // A blend's neighbours across its seam come from other views and meet near
      // the scene, not at a centre; the nearest meeting is the one along the seam.
      if (!meets.empty()) {
        centres[v] = mesh.vertices[v].single_fragment >= 0
                         ? Median(meets)
                         : *std::min_element(meets.begin(), meets.end());
      }
    }
  }
  return centres;
}

SamplingFit FitSamplingDepths(const RayMesh& mesh,
                              std::span<const std::optional<double>> scene_depths,
                              double reference_z, const SamplingOptions& options) {
  RequireOneFrame(mesh);
  RAYSPACE_CHECK(scene_depths.size() == mesh.vertices.size(),
                 "one scene depth (or none) per vertex");
  FitData data{mesh, scene_depths, reference_z, 0, 0, {}};
  std::vector<double> scales;
  for (size_t v = 0; v < scene_depths.size(); ++v) {
    if (mesh.vertices[v].covered && scene_depths[v] && *scene_depths[v] > reference_z) {
      data.data_vertices.push_back(static_cast<int>(v));
      scales.push_back(*scene_depths[v] - reference_z);
    }
  }
  if (data.data_vertices.empty()) {
    throw InputError("sampling planes: no mesh vertex sees the scene in front of the cameras");
  }
  data.median_scale = Median(scales);
  // Reason: sampling points must stay strictly beyond the centres of projection
  // (w_i > 0); 1e-3 of the typical depth keeps w_i well away from 0.
  data.min_gap = 1e-3 * data.median_scale;

  SamplingFit fit;
  fit.reference_z = reference_z;
  fit.vertices_with_depth = static_cast<int>(data.data_vertices.size());
  // Fit only as many parameters as the scene needs: one plane, then a coarse
  // grid, then one depth per vertex; the first that meets the tolerances (or the
  // forced one) is chosen.
  std::optional<size_t> best;  // the usable trial with the smallest p90 so far
  std::vector<std::vector<double>> trial_depths;
  auto accept = [&](SamplingModel model, int parameters, Solved solved) {
    SamplingFit::Trial trial{model,        parameters,    std::nan(""),
                             std::nan(""), solved.usable, solved.message};
    if (solved.usable) {
      const std::vector<double> errors = data.RelativeErrors(solved.depths);
      trial.median_relative_error = Median(errors);
      trial.p90_relative_error = Percentile(errors, 0.9);
      if (!best || trial.p90_relative_error < fit.trials[*best].p90_relative_error) {
        best = fit.trials.size();
      }
    }
    fit.trials.push_back(trial);
    trial_depths.push_back(std::move(solved.depths));
    if (options.force_model) {
      if (!solved.usable) {
        throw std::runtime_error("sampling planes: Ceres found no usable " +
                                 std::string(ToString(model)) + " fit (" + trial.solver_message +
                                 ")");
      }
      return *options.force_model == model;
    }
    return solved.usable && trial.median_relative_error <= options.tolerance &&
           trial.p90_relative_error <= options.tolerance_p90;
  };
  auto wanted = [&](SamplingModel model) {
    return !options.force_model || *options.force_model == model;
  };
  const Solved plane = FitSinglePlane(data, options);
  const std::vector<double> plane_depths = plane.depths;
  bool done = wanted(SamplingModel::kSinglePlane) && accept(SamplingModel::kSinglePlane, 3, plane);
  if (!done) {
    const Solved grid = FitCoarseGrid(data, plane_depths, options);
    const std::vector<double> grid_depths = grid.depths;
    done = wanted(SamplingModel::kCoarseGrid) &&
           accept(SamplingModel::kCoarseGrid, CoarseGridParameters(mesh, options), grid);
    if (!done) {
      int covered = 0;
      for (const VertexRay& v : mesh.vertices) covered += v.covered ? 1 : 0;
      done = accept(SamplingModel::kPerVertex, covered, FitPerVertex(data, grid_depths, options));
    }
  }
  size_t chosen = fit.trials.size() - 1;
  fit.within_tolerance = done;
  if (!done) {
    if (!best) {
      throw std::runtime_error("sampling planes: Ceres found no usable fit (" +
                               fit.trials.back().solver_message + ")");
    }
    chosen = *best;
  }
  const SamplingFit::Trial& trial = fit.trials[chosen];
  fit.model = trial.model;
  fit.parameters = trial.parameters;
  fit.median_relative_error = trial.median_relative_error;
  fit.p90_relative_error = trial.p90_relative_error;
  fit.depths = std::move(trial_depths[chosen]);

  fit.centre_depths = CentreDepths(mesh, reference_z);
  fit.weights.resize(fit.depths.size());
  for (size_t v = 0; v < fit.depths.size(); ++v) {
    fit.weights[v] = std::max(fit.depths[v] - fit.centre_depths[v], data.min_gap);
  }
  return fit;
}

namespace {

// Union-find root of vertex `v` (path halving).
int Root(std::vector<int>* parent, int v) {
  while ((*parent)[static_cast<size_t>(v)] != v) {
    (*parent)[static_cast<size_t>(v)] =
        (*parent)[static_cast<size_t>((*parent)[static_cast<size_t>(v)])];
    v = (*parent)[static_cast<size_t>(v)];
  }
  return v;
}

// All three vertices covered: the tiler renders the triangle.
bool Covered(const RayMesh& mesh, size_t triangle) {
  for (const int v : mesh.triangles[triangle]) {
    if (!mesh.vertices[static_cast<size_t>(v)].covered) return false;
  }
  return true;
}

// The within-triangle distortion of `triangle` (max/min local scale - 1 over the
// interior samples), appending the log scales of its samples to `log_scales`; none
// if a vertex lacks a scene depth, the scene points are collinear, or no sample has
// a finite scale.
std::optional<double> TriangleDistortion(const RayMesh& mesh, const SamplingWeights& weights,
                                         std::span<const std::optional<double>> scene_depths,
                                         int triangle, std::vector<double>* log_scales) {
  // Interior sample points (barycentric): away from the edges so that the
  // central differences below stay inside the triangle.
  static const std::array<Eigen::Vector3d, 6> kSamples = {
      Eigen::Vector3d(4, 1, 1) / 6, Eigen::Vector3d(1, 4, 1) / 6, Eigen::Vector3d(1, 1, 4) / 6,
      Eigen::Vector3d(1, 2, 2) / 5, Eigen::Vector3d(2, 1, 2) / 5, Eigen::Vector3d(2, 2, 1) / 5};
  constexpr double kStepPx = 0.25;
  const auto& tri = mesh.triangles[static_cast<size_t>(triangle)];
  std::array<Eigen::Vector3d, 3> scene_points;
  std::array<Eigen::Vector2d, 3> corners;
  for (int i = 0; i < 3; ++i) {
    const auto v = static_cast<size_t>(tri[static_cast<size_t>(i)]);
    if (!mesh.vertices[v].covered || !scene_depths[v]) return std::nullopt;
    scene_points[static_cast<size_t>(i)] = PointAtDepth(mesh.vertices[v].stuv, *scene_depths[v]);
    corners[static_cast<size_t>(i)] = mesh.positions[v];
  }
  // The scene plane through the three scene points (frame coordinates).
  const Eigen::Vector3d normal =
      (scene_points[1] - scene_points[0]).cross(scene_points[2] - scene_points[0]);
  if (normal.norm() < 1e-12 * (scene_points[1] - scene_points[0]).squaredNorm()) {
    return std::nullopt;
  }
  const TriangleSamplingMap map = MakeTriangleSamplingMap(mesh, weights, triangle);
  auto scene_point = [&](const Eigen::Vector2d& q) -> std::optional<Eigen::Vector3d> {
    const Eigen::Vector3d h(q.x(), q.y(), 1.0);
    const Eigen::Vector4d r = map.numerator * h / map.denominator.dot(h);
    const Eigen::Vector3d origin(r[2], r[3], 0), direction(r[0] - r[2], r[1] - r[3], 1);
    const double along = normal.dot(direction);
    if (std::abs(along) < 1e-12 * normal.norm() * direction.norm()) return std::nullopt;
    const double z = normal.dot(scene_points[0] - origin) / along;
    return origin + z * direction;
  };
  double min_scale = std::numeric_limits<double>::infinity(), max_scale = 0;
  for (const Eigen::Vector3d& b : kSamples) {
    const Eigen::Vector2d q = b[0] * corners[0] + b[1] * corners[1] + b[2] * corners[2];
    const auto px = scene_point(q + Eigen::Vector2d(kStepPx, 0));
    const auto mx = scene_point(q - Eigen::Vector2d(kStepPx, 0));
    const auto py = scene_point(q + Eigen::Vector2d(0, kStepPx));
    const auto my = scene_point(q - Eigen::Vector2d(0, kStepPx));
    if (!px || !mx || !py || !my) continue;
    const Eigen::Vector3d jx = (*px - *mx) / (2 * kStepPx), jy = (*py - *my) / (2 * kStepPx);
    // Frame units -> world metres: frame coordinates are world / spacing.
    const double scale = std::sqrt(jx.cross(jy).norm()) * mesh.frame.spacing;
    if (!(scale > 0) || !std::isfinite(scale)) continue;
    min_scale = std::min(min_scale, scale);
    max_scale = std::max(max_scale, scale);
    if (log_scales) log_scales->push_back(std::log(scale));
  }
  if (!(max_scale > 0)) return std::nullopt;
  return max_scale / min_scale - 1;
}

// Only weight ratios inside a triangle matter, so each applied region's weights
// may be scaled by one factor k without changing its interior triangles. Its
// vertices shared with a uniform group (a copy beside it) carry the group's weight;
// k = the geometric mean of group weight / fitted weight over them makes the
// region's own vertices next to them agree with it as well as one factor can.
void ScaleToTheirBorders(const RayMesh& mesh, const std::vector<std::vector<int>>& regions,
                         const RegionalSampling& result, const std::vector<bool>& uniform,
                         const SamplingWeights& fitted, SamplingWeights* weights) {
  std::vector<char> grouped(mesh.vertices.size(), 0), seen(mesh.vertices.size(), 0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!uniform[t]) continue;
    for (const int v : mesh.triangles[t]) grouped[static_cast<size_t>(v)] = 1;
  }
  for (size_t r = 0; r < regions.size(); ++r) {
    if (!result.regions[r].applied) continue;
    std::vector<size_t> own;
    double log_sum = 0;
    int borders = 0;
    for (const int t : regions[r]) {
      for (const int vi : mesh.triangles[static_cast<size_t>(t)]) {
        const auto v = static_cast<size_t>(vi);
        if (seen[v]) continue;
        seen[v] = 1;
        if (grouped[v]) {
          log_sum += std::log((*weights)[v] / fitted[v]);
          ++borders;
        } else {
          own.push_back(v);
        }
      }
    }
    if (borders == 0) continue;
    const double k = std::exp(log_sum / borders);
    for (const size_t v : own) (*weights)[v] = k * fitted[v];
  }
}

}  // namespace

int UniformOverTriangles(const RayMesh& mesh, const std::vector<bool>& uniform,
                         SamplingWeights* weights) {
  if (weights->empty()) return 0;
  RAYSPACE_CHECK(weights->size() == mesh.vertices.size(), "one weight per vertex");
  RAYSPACE_CHECK(uniform.size() == mesh.triangles.size(), "one flag per triangle");
  // Vertices joined by the marked triangles: each group takes one weight.
  std::vector<int> parent(mesh.vertices.size());
  std::vector<bool> in_group(mesh.vertices.size(), false);
  for (size_t v = 0; v < parent.size(); ++v) parent[v] = static_cast<int>(v);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!uniform[t]) continue;
    const auto& tri = mesh.triangles[t];
    for (const int v : tri) in_group[static_cast<size_t>(v)] = true;
    const int root = Root(&parent, tri[0]);
    for (int i = 1; i < 3; ++i) {
      const int other = Root(&parent, tri[static_cast<size_t>(i)]);
      if (other != root) parent[static_cast<size_t>(other)] = root;
    }
  }
  std::vector<double> sum(mesh.vertices.size(), 0.0);
  std::vector<int> count(mesh.vertices.size(), 0);
  for (size_t v = 0; v < parent.size(); ++v) {
    if (!in_group[v]) continue;
    const auto root = static_cast<size_t>(Root(&parent, static_cast<int>(v)));
    sum[root] += (*weights)[v];
    ++count[root];
  }
  int set = 0;
  for (size_t v = 0; v < parent.size(); ++v) {
    if (!in_group[v]) continue;
    const auto root = static_cast<size_t>(Root(&parent, static_cast<int>(v)));
    (*weights)[v] = sum[root] / count[root];
    ++set;
  }
  return set;
}

int UniformOverCopies(const RayMesh& mesh, SamplingWeights* weights) {
  std::vector<bool> copied(mesh.triangles.size(), false);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    copied[t] = CopyFragment(mesh, static_cast<int>(t)) >= 0;
  }
  return UniformOverTriangles(mesh, copied, weights);
}

std::vector<std::vector<int>> RayLookupRegions(const RayMesh& mesh, bool copy_path) {
  // A looked-up triangle's source: fragment f if its three vertices take only f's
  // rays, else -1 (a blend of fragments); -2: not looked up.
  std::vector<int> source(mesh.triangles.size(), -2);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!Covered(mesh, t) || (copy_path && CopyFragment(mesh, static_cast<int>(t)) >= 0)) continue;
    const auto& tri = mesh.triangles[t];
    const int f = mesh.vertices[static_cast<size_t>(tri[0])].single_fragment;
    source[t] = f;
    for (const int v : tri) {
      if (mesh.vertices[static_cast<size_t>(v)].single_fragment != f) source[t] = -1;
    }
  }
  // Triangles of one source joined by a shared vertex; vertices are keyed by
  // (vertex, source) so that sources meeting at a vertex stay apart.
  int sources = static_cast<int>(mesh.fragments.size()) + 1;
  for (const VertexRay& v : mesh.vertices) sources = std::max(sources, v.single_fragment + 2);
  auto key = [&](int v, int s) { return v * sources + (s + 1); };
  std::vector<int> parent(mesh.vertices.size() * static_cast<size_t>(sources));
  for (size_t k = 0; k < parent.size(); ++k) parent[k] = static_cast<int>(k);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (source[t] < -1) continue;
    const auto& tri = mesh.triangles[t];
    const int root = Root(&parent, key(tri[0], source[t]));
    for (int i = 1; i < 3; ++i) {
      const int other = Root(&parent, key(tri[static_cast<size_t>(i)], source[t]));
      if (other != root) parent[static_cast<size_t>(other)] = root;
    }
  }
  // Regions numbered in the order of their first triangle (row-major cells).
  std::vector<int> region_of_root(parent.size(), -1);
  std::vector<std::vector<int>> regions;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (source[t] < -1) continue;
    const auto root = static_cast<size_t>(Root(&parent, key(mesh.triangles[t][0], source[t])));
    if (region_of_root[root] < 0) {
      region_of_root[root] = static_cast<int>(regions.size());
      regions.emplace_back();
    }
    regions[static_cast<size_t>(region_of_root[root])].push_back(static_cast<int>(t));
  }
  return regions;
}

RegionalSampling ApplyWhereTheyHelp(const RayMesh& mesh, const SamplingWeights& fitted,
                                    std::span<const std::optional<double>> scene_depths,
                                    bool copy_path) {
  RequireOneFrame(mesh);
  RAYSPACE_CHECK(fitted.size() == mesh.vertices.size(), "one fitted weight per vertex");
  RAYSPACE_CHECK(scene_depths.size() == mesh.vertices.size(),
                 "one scene depth (or none) per vertex");
  RegionalSampling result;
  const std::vector<std::vector<int>> regions = RayLookupRegions(mesh, copy_path);
  // The mean within-triangle distortion of each region under `weights` (ratio and
  // log ratio), and the number of its triangles that can be measured.
  struct Means {
    double ratio = 0, log_ratio = 0;
    int measured = 0;
  };
  auto measure = [&](const SamplingWeights& weights, size_t r) {
    Means means;
    for (const int t : regions[r]) {
      if (const auto within = TriangleDistortion(mesh, weights, scene_depths, t, nullptr)) {
        means.ratio += *within;
        means.log_ratio += std::log1p(*within);
        ++means.measured;
      }
    }
    if (means.measured > 0) {
      means.ratio /= means.measured;
      means.log_ratio /= means.measured;
    }
    return means;
  };
  result.regions.resize(regions.size());
  for (size_t r = 0; r < regions.size(); ++r) {
    RegionSampling& region = result.regions[r];
    region.triangles = regions[r];
    const Means before = measure({}, r);
    region.measured_triangles = before.measured;
    region.within_triangle_mean_before = before.ratio;
    region.within_triangle_log_mean_before = before.log_ratio;
    region.applied = region.measured_triangles > 0;
    for (const int t : regions[r]) {
      for (const int v : mesh.triangles[static_cast<size_t>(t)]) {
        region.bounds.extend(mesh.positions[static_cast<size_t>(v)]);
      }
    }
  }
  // Copied triangles and the regions not applied take one weight per connected
  // group; the others keep the fitted weights. Making a region uniform can change
  // the weight of vertices it shares with a copy that borders other regions, so
  // the regions are measured again until none turns: regions only ever turn off,
  // so this ends after at most regions + 1 rounds, and every region left applied
  // reduces its distortion under the final weights.
  bool turned = true;
  while (turned) {
    std::vector<bool> uniform(mesh.triangles.size(), false);
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      uniform[t] = copy_path && CopyFragment(mesh, static_cast<int>(t)) >= 0;
    }
    for (const RegionSampling& region : result.regions) {
      if (region.applied) continue;
      for (const int t : region.triangles) uniform[static_cast<size_t>(t)] = true;
    }
    result.weights = fitted;
    result.uniform_vertices = UniformOverTriangles(mesh, uniform, &result.weights);
    ScaleToTheirBorders(mesh, regions, result, uniform, fitted, &result.weights);
    turned = false;
    for (size_t r = 0; r < regions.size(); ++r) {
      RegionSampling& region = result.regions[r];
      if (!region.applied) continue;
      const Means after = measure(result.weights, r);
      region.within_triangle_mean_fitted = after.ratio;
      region.within_triangle_log_mean_fitted = after.log_ratio;
      if (!(after.log_ratio < region.within_triangle_log_mean_before)) {
        region.applied = false;
        turned = true;
      }
    }
  }
  for (RegionSampling& region : result.regions) {
    result.applied_regions += region.applied ? 1 : 0;
    // Uniform where not applied: its rays are the affine ones, as before.
    region.within_triangle_mean_after =
        region.applied ? region.within_triangle_mean_fitted : region.within_triangle_mean_before;
    region.within_triangle_log_mean_after = region.applied ? region.within_triangle_log_mean_fitted
                                                           : region.within_triangle_log_mean_before;
  }
  if (result.applied_regions == 0) result.weights.clear();
  return result;
}

DistortionStats MeasureDistortion(const RayMesh& mesh, const SamplingWeights& weights,
                                  std::span<const std::optional<double>> scene_depths) {
  RequireOneFrame(mesh);
  RAYSPACE_CHECK(scene_depths.size() == mesh.vertices.size(),
                 "one scene depth (or none) per vertex");
  DistortionStats stats;
  std::vector<double> log_scales;
  double within_sum = 0, log_sum = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const std::optional<double> within =
        TriangleDistortion(mesh, weights, scene_depths, static_cast<int>(t), &log_scales);
    if (!within) continue;
    within_sum += *within;
    log_sum += std::log1p(*within);
    stats.within_triangle_max = std::max(stats.within_triangle_max, *within);
    ++stats.triangles;
  }
  if (stats.triangles > 0) {
    stats.within_triangle_mean = within_sum / stats.triangles;
    stats.within_triangle_log_mean = log_sum / stats.triangles;
  }
  if (log_scales.size() > 1) {
    double mean = 0;
    for (const double l : log_scales) mean += l;
    mean /= static_cast<double>(log_scales.size());
    double variance = 0;
    for (const double l : log_scales) variance += (l - mean) * (l - mean);
    stats.log_scale_stddev = std::sqrt(variance / static_cast<double>(log_scales.size() - 1));
  }
  return stats;
}

}  // namespace rayspace::mosaic

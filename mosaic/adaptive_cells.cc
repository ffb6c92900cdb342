#include "mosaic/adaptive_cells.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Dense>

#include "base/error.h"

namespace rayspace::mosaic {
namespace {

// The plane depths (fractions of the frame spacing from the uv plane) at which a
// ray's deviation is measured: the proxy plane and half-way to the views.
constexpr double kDepths[] = {1.0, 0.5};

// A candidate cell [a, b] x [c, d] in fine grid line indices.
struct Cell {
  int a, b, c, d;
};

struct Verdict {
  bool accept = true;
  bool split_x = false, split_y = false;
  double error_px = 0;  // accepted cells: their error
};

// Every `step`-th line of 0..n, and n.
std::vector<int> EveryStep(int n, int step) {
  std::vector<int> lines;
  for (int i = 0; i < n; i += step) lines.push_back(i);
  lines.push_back(n);
  return lines;
}

// The cell's interpolation of its corner rays at fractional position (fx, fy) in
// [0,1]^2, and the interpolating triangle's derivatives per output pixel: the
// grid's triangle rule (mosaic/ray_mesh.h), (v00, v10, v11) where fy <= fx.
struct Interpolation {
  Eigen::Vector4d ray;
  Eigen::Vector4d d_dx, d_dy;
};

class CellJudge {
 public:
  CellJudge(const RayMesh& fine, double tolerance_px) : fine_(fine), tolerance_px_(tolerance_px) {}

  Verdict Judge(const Cell& cell) const {
    Verdict verdict;
    const bool wide = cell.b - cell.a > 1, tall = cell.d - cell.c > 1;
    if (!wide && !tall) return verdict;
    auto reject = [&](bool x, bool y) {
      verdict.accept = false;
      verdict.split_x = x && wide;
      verdict.split_y = y && tall;
      if (!verdict.split_x && !verdict.split_y) {  // the one that can be halved
        verdict.split_x = wide;
        verdict.split_y = !wide;
      }
      return verdict;
    };

    // One frame for the whole cell.
    const int frame = ColumnFrame(cell.a);
    for (int i = cell.a + 1; i < cell.b; ++i) {
      if (ColumnFrame(i) != frame) return reject(true, false);
    }

    // Coverage: all fine vertices covered or all not; a triangle whose corners
    // are copied from one fragment holds only vertices of that fragment. Where
    // that fails, the interval along which coverage changes is halved (a border
    // along x splits rows only).
    const VertexRay& v00 = Vertex(cell.a, cell.c);
    const std::array<int, 2> copy = {
        CommonFragment(v00, Vertex(cell.b, cell.c), Vertex(cell.b, cell.d)),
        CommonFragment(v00, Vertex(cell.b, cell.d), Vertex(cell.a, cell.d))};
    const double x0 = fine_.column_x[cell.a], w = fine_.column_x[cell.b] - x0;
    const double y0 = fine_.row_y[cell.c], h = fine_.row_y[cell.d] - y0;
    bool mixed = false;
    for (int j = cell.c; j <= cell.d && !mixed; ++j) {
      for (int i = cell.a; i <= cell.b && !mixed; ++i) {
        const VertexRay& v = Vertex(i, j);
        const bool upper = (fine_.row_y[j] - y0) / h <= (fine_.column_x[i] - x0) / w;
        const int triangle_copy = copy[upper ? 0 : 1];
        mixed =
            v.covered != v00.covered || (triangle_copy >= 0 && v.single_fragment != triangle_copy);
      }
    }
    if (mixed) {
      auto key = [&](int i, int j) {
        const VertexRay& v = Vertex(i, j);
        return std::pair(v.covered, v.single_fragment);
      };
      bool along_x = false, along_y = false;
      for (int j = cell.c; j <= cell.d; ++j) {
        for (int i = cell.a; i <= cell.b; ++i) {
          along_x |= key(i, j) != key(cell.a, j);
          along_y |= key(i, j) != key(i, cell.c);
        }
      }
      return reject(along_x, along_y);
    }
    if (!v00.covered) return verdict;  // nothing is rendered there

    // Deviation of the rays from the cell's interpolation, and from linear
    // interpolation along its rows (x) and its columns (y).
    const Eigen::Vector4d r00 = Ray(cell.a, cell.c, frame), r10 = Ray(cell.b, cell.c, frame);
    const Eigen::Vector4d r01 = Ray(cell.a, cell.d, frame), r11 = Ray(cell.b, cell.d, frame);
    double error = 0, along_x = 0, along_y = 0;
    for (int j = cell.c; j <= cell.d; ++j) {
      const double fy = (fine_.row_y[j] - y0) / h;
      const Eigen::Vector4d left = Ray(cell.a, j, frame), right = Ray(cell.b, j, frame);
      for (int i = cell.a; i <= cell.b; ++i) {
        const bool corner = (i == cell.a || i == cell.b) && (j == cell.c || j == cell.d);
        if (corner) continue;
        const double fx = (fine_.column_x[i] - x0) / w;
        const Eigen::Vector4d ray = Ray(i, j, frame);
        const Interpolation cell_ray = Interpolate(r00, r10, r01, r11, fx, fy, w, h);
        error = std::max(error, DisplacementPx(ray - cell_ray.ray, cell_ray));
        along_x = std::max(along_x, DisplacementPx(ray - ((1 - fx) * left + fx * right), cell_ray));
        const Eigen::Vector4d top = Ray(i, cell.c, frame), bottom = Ray(i, cell.d, frame);
        along_y = std::max(along_y, DisplacementPx(ray - ((1 - fy) * top + fy * bottom), cell_ray));
      }
    }
    if (error <= tolerance_px_) {
      verdict.error_px = error;
      return verdict;
    }
    const bool x = along_x > tolerance_px_, y = along_y > tolerance_px_;
    if (x || y) return reject(x, y);
    // Only the cross term misfits: halve the longer side.
    return reject(cell.b - cell.a >= cell.d - cell.c, cell.b - cell.a < cell.d - cell.c);
  }

 private:
  const VertexRay& Vertex(int i, int j) const { return fine_.vertices[VertexIndex(fine_, i, j)]; }

  Eigen::Vector4d Ray(int i, int j, int frame) const {
    const int v = VertexIndex(fine_, i, j);
    return fine_.frames.empty() ? fine_.vertices[v].stuv : VertexRayIn(fine_, v, frame);
  }

  int ColumnFrame(int column) const {
    return fine_.frames.empty() ? 0 : fine_.column_frame[column];
  }

  // The fragment all three vertices are copied from, or -1.
  static int CommonFragment(const VertexRay& a, const VertexRay& b, const VertexRay& c) {
    const int f = a.single_fragment;
    return f >= 0 && b.single_fragment == f && c.single_fragment == f ? f : -1;
  }

  static Interpolation Interpolate(const Eigen::Vector4d& r00, const Eigen::Vector4d& r10,
                                   const Eigen::Vector4d& r01, const Eigen::Vector4d& r11,
                                   double fx, double fy, double w, double h) {
    if (fy <= fx) {  // (v00, v10, v11)
      return {(1 - fx) * r00 + (fx - fy) * r10 + fy * r11, (r10 - r00) / w, (r11 - r10) / h};
    }
    return {(1 - fy) * r00 + fx * r11 + (fy - fx) * r01, (r11 - r01) / w, (r01 - r00) / h};
  }

  // The largest displacement (output pixels) of the planes at kDepths by a ray
  // deviation `d`, through the interpolation's Jacobian. A plane the cell's rays
  // meet in (nearly) one point has no pixel scale: any deviation there counts as
  // unbounded, so the cell is split.
  static double DisplacementPx(const Eigen::Vector4d& d, const Interpolation& at) {
    double worst = 0;
    for (const double z : kDepths) {
      const Eigen::Vector2d d_z = (1 - z) * d.tail<2>() + z * d.head<2>();
      Eigen::Matrix2d jacobian;
      jacobian.col(0) = (1 - z) * at.d_dx.tail<2>() + z * at.d_dx.head<2>();
      jacobian.col(1) = (1 - z) * at.d_dy.tail<2>() + z * at.d_dy.head<2>();
      const double det = jacobian.determinant();
      // Relative to the Jacobian's own size: 1e-12 of it is rounding, not scale.
      if (!(std::abs(det) > 1e-12 * jacobian.squaredNorm())) {
        if (d_z.squaredNorm() > 0) return std::numeric_limits<double>::infinity();
        continue;
      }
      worst = std::max(worst, (jacobian.inverse() * d_z).norm());
    }
    return worst;
  }

  const RayMesh& fine_;
  double tolerance_px_;
};

// Inserts the midpoint of every interval of `lines` marked in `split`.
void Split(std::vector<int>& lines, const std::vector<char>& split) {
  std::vector<int> out;
  for (size_t k = 0; k + 1 < lines.size(); ++k) {
    out.push_back(lines[k]);
    if (split[k]) out.push_back((lines[k] + lines[k + 1]) / 2);
  }
  out.push_back(lines.back());
  lines = std::move(out);
}

std::vector<double> Positions(const std::vector<double>& fine, const std::vector<int>& lines) {
  std::vector<double> out;
  for (int k : lines) out.push_back(fine[k]);
  return out;
}

int MinMaxSide(const std::vector<double>& lines, bool largest) {
  double side = largest ? 0 : std::numeric_limits<double>::infinity();
  for (size_t k = 0; k + 1 < lines.size(); ++k) {
    const double s = lines[k + 1] - lines[k];
    side = largest ? std::max(side, s) : std::min(side, s);
  }
  return static_cast<int>(std::lround(side));
}

}  // namespace

RayMesh AdaptCells(const RayMesh& fine, const AdaptiveCellSpec& spec, CellAdaptation* adaptation) {
  RAYSPACE_CHECK(fine.cell_px == spec.min_px && spec.min_px >= 1 && spec.max_px >= spec.min_px &&
                     spec.tolerance_px > 0,
                 "fine cell " << fine.cell_px << ", spec " << spec.min_px << ".." << spec.max_px);
  const int step = std::max(1, spec.max_px / spec.min_px);
  std::vector<int> columns = EveryStep(fine.cells_x, step), rows = EveryStep(fine.cells_y, step);
  const CellJudge judge(fine, spec.tolerance_px);
  double max_error = 0;
  while (true) {
    const int nx = static_cast<int>(columns.size()) - 1, ny = static_cast<int>(rows.size()) - 1;
    std::vector<Verdict> verdicts(static_cast<size_t>(nx) * ny);
    tbb::parallel_for(0, ny, [&](int J) {
      for (int I = 0; I < nx; ++I) {
        verdicts[static_cast<size_t>(J) * nx + I] =
            judge.Judge({columns[I], columns[I + 1], rows[J], rows[J + 1]});
      }
    });
    std::vector<char> split_x(nx, 0), split_y(ny, 0);
    bool any = false;
    max_error = 0;
    for (int J = 0; J < ny; ++J) {
      for (int I = 0; I < nx; ++I) {
        const Verdict& v = verdicts[static_cast<size_t>(J) * nx + I];
        max_error = std::max(max_error, v.error_px);
        if (v.accept) continue;
        any = true;
        split_x[I] |= v.split_x;
        split_y[J] |= v.split_y;
      }
    }
    if (!any) break;
    Split(columns, split_x);
    Split(rows, split_y);
  }

  const bool unchanged = columns.size() == fine.column_x.size() && rows.size() == fine.row_y.size();
  RayMesh mesh = unchanged ? MakeGrid(fine.width, fine.height, fine.cell_px, fine.frame)
                           : MakeGrid(fine.width, fine.height, Positions(fine.column_x, columns),
                                      Positions(fine.row_y, rows), fine.frame);
  mesh.fragments = fine.fragments;
  mesh.frames = fine.frames;
  if (!fine.frames.empty()) {
    for (size_t I = 0; I + 1 < columns.size(); ++I) {
      mesh.column_frame.push_back(fine.column_frame[columns[I]]);
    }
  }
  for (size_t J = 0; J < rows.size(); ++J) {
    for (size_t I = 0; I < columns.size(); ++I) {
      mesh.vertices[VertexIndex(mesh, static_cast<int>(I), static_cast<int>(J))] =
          fine.vertices[VertexIndex(fine, columns[I], rows[J])];
    }
  }
  if (adaptation != nullptr) {
    adaptation->fine_cell_px = fine.cell_px;
    adaptation->fine_cells = fine.cells_x * fine.cells_y;
    adaptation->cells = mesh.cells_x * mesh.cells_y;
    adaptation->columns = mesh.cells_x;
    adaptation->rows = mesh.cells_y;
    adaptation->min_cell_px =
        std::min(MinMaxSide(mesh.column_x, false), MinMaxSide(mesh.row_y, false));
    adaptation->max_cell_px =
        std::max(MinMaxSide(mesh.column_x, true), MinMaxSide(mesh.row_y, true));
    adaptation->max_error_px = max_error;
    adaptation->tolerance_px = spec.tolerance_px;
  }
  return mesh;
}

}  // namespace rayspace::mosaic

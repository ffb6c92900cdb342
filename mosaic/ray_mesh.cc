#include "mosaic/ray_mesh.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

#include "base/error.h"
#include "calib/sequence.h"
#include "mosaic/adaptive_cells.h"
#include "mosaic/fragment.h"
#include "mosaic/layout.h"
#include "mosaic/mosaic_frame.h"
#include "mosaic/ray_blending.h"

namespace rayspace::mosaic {

namespace {

// The vertices and triangles of a grid on mesh.column_x and mesh.row_y.
void FillGrid(RayMesh& mesh) {
  mesh.cells_x = static_cast<int>(mesh.column_x.size()) - 1;
  mesh.cells_y = static_cast<int>(mesh.row_y.size()) - 1;
  const int nx = mesh.cells_x + 1, ny = mesh.cells_y + 1;
  mesh.positions.resize(static_cast<size_t>(nx) * ny);
  mesh.vertices.assign(mesh.positions.size(), VertexRay{});
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      mesh.positions[VertexIndex(mesh, i, j)] = {mesh.column_x[i], mesh.row_y[j]};
    }
  }
  mesh.triangles.reserve(static_cast<size_t>(mesh.cells_x) * mesh.cells_y * 2);
  for (int j = 0; j < mesh.cells_y; ++j) {
    for (int i = 0; i < mesh.cells_x; ++i) {
      const int v00 = VertexIndex(mesh, i, j), v10 = VertexIndex(mesh, i + 1, j);
      const int v01 = VertexIndex(mesh, i, j + 1), v11 = VertexIndex(mesh, i + 1, j + 1);
      mesh.triangles.push_back({v00, v10, v11});
      mesh.triangles.push_back({v00, v11, v01});
    }
  }
}

std::vector<double> UniformLines(int size, int cell_px) {
  std::vector<double> lines = {-0.5};
  for (int i = 1; lines.back() < size - 0.5; ++i) {
    lines.push_back(-0.5 + std::min(int64_t{i} * cell_px, int64_t{size}));
  }
  return lines;
}

bool ValidLines(const std::vector<double>& lines, int size) {
  if (lines.size() < 2 || lines.front() != -0.5 || lines.back() != size - 0.5) return false;
  for (size_t i = 1; i < lines.size(); ++i) {
    if (!(lines[i] > lines[i - 1])) return false;
  }
  return true;
}

// The interval of `lines` holding x, clamped to 0..lines.size() - 2.
int LineInterval(const std::vector<double>& lines, double x) {
  const auto above = std::upper_bound(lines.begin() + 1, lines.end() - 1, x);
  return static_cast<int>(above - lines.begin()) - 1;
}

}  // namespace

RayMesh MakeGrid(int width, int height, int cell_px, const glc::TwoPlaneFrame& frame) {
  RAYSPACE_CHECK(width >= 1 && height >= 1 && cell_px >= 1,
                 width << " x " << height << ", cell " << cell_px);
  RayMesh mesh;
  mesh.width = width;
  mesh.height = height;
  mesh.frame = frame;
  mesh.cell_px = cell_px;
  mesh.column_x = UniformLines(width, cell_px);
  mesh.row_y = UniformLines(height, cell_px);
  FillGrid(mesh);
  return mesh;
}

RayMesh MakeGrid(int width, int height, std::vector<double> column_x, std::vector<double> row_y,
                 const glc::TwoPlaneFrame& frame) {
  RAYSPACE_CHECK(
      width >= 1 && height >= 1 && ValidLines(column_x, width) && ValidLines(row_y, height),
      width << " x " << height << ", " << column_x.size() << " x " << row_y.size()
            << " grid lines");
  RayMesh mesh;
  mesh.width = width;
  mesh.height = height;
  mesh.frame = frame;
  mesh.column_x = std::move(column_x);
  mesh.row_y = std::move(row_y);
  FillGrid(mesh);
  return mesh;
}

int CellColumnAt(const RayMesh& mesh, double x) {
  if (mesh.cell_px > 0) {
    return std::clamp(static_cast<int>(std::floor((x + 0.5) / mesh.cell_px)), 0, mesh.cells_x - 1);
  }
  return LineInterval(mesh.column_x, x);
}

int CellRowAt(const RayMesh& mesh, double y) {
  if (mesh.cell_px > 0) {
    return std::clamp(static_cast<int>(std::floor((y + 0.5) / mesh.cell_px)), 0, mesh.cells_y - 1);
  }
  return LineInterval(mesh.row_y, y);
}

Eigen::Matrix3d TriangleBarycentricMap(const RayMesh& mesh, int triangle) {
  RAYSPACE_CHECK(triangle >= 0 && triangle < static_cast<int>(mesh.triangles.size()));
  const auto& t = mesh.triangles[triangle];
  Eigen::Matrix3d pixels;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector2d& p = mesh.positions[t[k]];
    pixels.col(k) << p.x(), p.y(), 1.0;
  }
  RAYSPACE_CHECK(std::abs(pixels.determinant()) > 1e-12, "degenerate triangle " << triangle);
  return pixels.inverse();
}

const glc::TwoPlaneFrame& FrameAt(const RayMesh& mesh, int index) {
  if (mesh.frames.empty()) return mesh.frame;
  RAYSPACE_CHECK(index >= 0 && index < static_cast<int>(mesh.frames.size()), "frame " << index);
  return mesh.frames[index];
}

int TriangleFrameIndex(const RayMesh& mesh, int triangle) {
  if (mesh.frames.empty()) return 0;
  return mesh.column_frame[(triangle / 2) % mesh.cells_x];
}

int VertexFrameIndex(const RayMesh& mesh, int vertex) {
  if (mesh.frames.empty()) return 0;
  const int column = vertex % (mesh.cells_x + 1);
  return mesh.column_frame[std::min(column, mesh.cells_x - 1)];
}

Eigen::Vector4d VertexRayIn(const RayMesh& mesh, int vertex, int frame_index) {
  const int own = VertexFrameIndex(mesh, vertex);
  const Eigen::Vector4d& stuv = mesh.vertices[vertex].stuv;
  if (own == frame_index) return stuv;
  const auto converted =
      glc::TryToTwoPlane(FrameAt(mesh, frame_index), glc::FromTwoPlane(FrameAt(mesh, own), stuv));
  RAYSPACE_CHECK(converted, "vertex " << vertex << " has no rays in frame " << frame_index);
  return *converted;
}

Eigen::Matrix<double, 4, 3> TriangleVertexRays(const RayMesh& mesh, int triangle, int frame_index) {
  const int frame = frame_index >= 0 ? frame_index : TriangleFrameIndex(mesh, triangle);
  const auto& t = mesh.triangles[triangle];
  Eigen::Matrix<double, 4, 3> rays;
  for (int k = 0; k < 3; ++k) {
    rays.col(k) = mesh.frames.empty() ? mesh.vertices[t[k]].stuv : VertexRayIn(mesh, t[k], frame);
  }
  return rays;
}

Eigen::Matrix<double, 4, 3> TriangleRayMap(const RayMesh& mesh, int triangle) {
  return TriangleVertexRays(mesh, triangle) * TriangleBarycentricMap(mesh, triangle);
}

int TriangleAt(const RayMesh& mesh, double x, double y) {
  const int i = CellColumnAt(mesh, x), j = CellRowAt(mesh, y);
  const double x0 = mesh.column_x[i], y0 = mesh.row_y[j];
  const double w = mesh.column_x[i + 1] - x0, h = mesh.row_y[j + 1] - y0;
  const bool upper = (y - y0) / h <= (x - x0) / w;
  return 2 * (j * mesh.cells_x + i) + (upper ? 0 : 1);
}

int CopyFragment(const RayMesh& mesh, int triangle) {
  const auto& t = mesh.triangles[triangle];
  const int f = mesh.vertices[t[0]].single_fragment;
  if (f < 0 || mesh.fragments[f].view_index < 0) return -1;
  // Pieces of one view placed alike are one copy (a view cut around a hole).
  for (int k = 1; k < 3; ++k) {
    const int g = mesh.vertices[t[k]].single_fragment;
    if (g == f) continue;
    if (g < 0 || mesh.fragments[g].view_index != mesh.fragments[f].view_index ||
        mesh.fragments[g].output_from_fragment.matrix() !=
            mesh.fragments[f].output_from_fragment.matrix()) {
      return -1;
    }
  }
  return f;
}

// --- MeshBuilder -------------------------------------------------------------

struct MeshBuilder::Impl {
  std::string where;
  std::vector<Fragment> fragments;
  // rays[f][k]: fragment f's rays in frame k, made when a vertex in frame k needs them.
  std::vector<std::vector<std::unique_ptr<FragmentRays>>> rays;
  // Per fragment: (vertex, stuv) for every vertex it covers, ascending vertex.
  std::vector<std::vector<std::pair<int, Eigen::Vector4d>>> contributions;
  RayMesh mesh;  // the uniform grid (the fine one for adaptive cells)
  MeshStats stats;
  std::optional<AdaptiveCellSpec> adaptive;
  RayMesh adapted;  // with `adaptive`: AdaptCells(mesh)
  CellAdaptation adaptation;

  void Adapt() {
    if (adaptive) adapted = AdaptCells(mesh, *adaptive, &adaptation);
  }

  std::string FragmentWhere(size_t f) const {
    return where + ": fragments[" + std::to_string(f) + "]";
  }

  std::vector<Eigen::Vector2d> PlacedPolygon(size_t f) const {
    return TransformPolygon(fragments[f].output_from_fragment, fragments[f].crop);
  }

  void CheckInsideImage(size_t f, const std::vector<Eigen::Vector2d>& placed) const {
    if (!PolygonIntersectsRect(placed, -0.5, -0.5, mesh.width - 0.5, mesh.height - 0.5)) {
      Eigen::AlignedBox2d box;
      for (const auto& p : placed) box.extend(p);
      std::ostringstream message;
      message << FragmentWhere(f) << ".placement: the placed fragment (bounding box x "
              << box.min().x() << ".." << box.max().x() << ", y " << box.min().y() << ".."
              << box.max().y() << ") lies entirely outside the " << mesh.width << " x "
              << mesh.height << " output image";
      throw InputError(message.str());
    }
  }

  // The vertices fragment f covers and its rays there.
  std::vector<std::pair<int, Eigen::Vector4d>> Evaluate(size_t f) {
    const auto placed = PlacedPolygon(f);
    Eigen::AlignedBox2d box;
    for (const auto& p : placed) box.extend(p);
    // Every vertex in the box: the grid lines from the cell holding its corner on.
    const int i0 = CellColumnAt(mesh, box.min().x()), i1 = CellColumnAt(mesh, box.max().x()) + 1;
    const int j0 = CellRowAt(mesh, box.min().y()), j1 = CellRowAt(mesh, box.max().y()) + 1;
    std::vector<int> covered;
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const int v = VertexIndex(mesh, i, j);
        if (PointInPolygon(placed, mesh.positions[v])) covered.push_back(v);
      }
    }
    const Eigen::Affine2d fragment_from_output = fragments[f].output_from_fragment.inverse();
    std::vector<std::pair<int, Eigen::Vector4d>> out(covered.size());
    std::vector<char> failed(covered.size(), 0);
    for (int v : covered) {
      const int k = VertexFrameIndex(mesh, v);
      if (!rays[f][k]) {
        std::string what = FragmentWhere(f) + ".source";
        if (!mesh.frames.empty()) what += " (in " + where + ": frames[" + std::to_string(k) + "])";
        rays[f][k] = std::make_unique<FragmentRays>(fragments[f], FrameAt(mesh, k), what);
      }
    }
    tbb::parallel_for(size_t{0}, covered.size(), [&](size_t k) {
      const int v = covered[k];
      const auto stuv =
          rays[f][VertexFrameIndex(mesh, v)]->At(fragment_from_output * mesh.positions[v]);
      out[k] = {v, stuv.value_or(Eigen::Vector4d::Zero())};
      failed[k] = !stuv;
    });
    for (size_t k = 0; k < covered.size(); ++k) {
      if (failed[k]) {
        const Eigen::Vector2d p = fragment_from_output * mesh.positions[covered[k]];
        std::ostringstream message;
        message << FragmentWhere(f) << ": the ray at fragment pixel (" << p.x() << ", " << p.y()
                << ") has no two-plane coordinates in the mosaic frame"
                << (mesh.frames.empty()
                        ? std::string()
                        : " frames[" + std::to_string(VertexFrameIndex(mesh, covered[k])) + "]")
                << " (parallel to its planes, or outside the lens model)";
        throw InputError(message.str());
      }
    }
    stats.ray_evaluations += static_cast<int64_t>(out.size());
    return out;
  }

  // Several frames: every covered vertex ray among `vertices` must be within
  // kMaxRayAngleDeg of the normal of each frame that interpolates it (the frames
  // of the cell columns on either side).
  void CheckFrames(const std::vector<int>& vertices) const {
    if (mesh.frames.empty()) return;
    const double min_cos = std::cos(kMaxRayAngleDeg * std::numbers::pi / 180.0);
    for (int v : vertices) {
      if (!mesh.vertices[v].covered) continue;
      const int column = v % (mesh.cells_x + 1);
      const glc::Ray ray =
          glc::FromTwoPlane(FrameAt(mesh, VertexFrameIndex(mesh, v)), mesh.vertices[v].stuv);
      for (const int c : {column - 1, column}) {
        if (c < 0 || c >= mesh.cells_x) continue;
        const int k = mesh.column_frame[c];
        const Eigen::Vector3d normal = mesh.frames[k].world_from_frame.linear().col(2);
        const double cosine = ray.direction.normalized().dot(normal);
        if (!(cosine >= min_cos) || !glc::TryToTwoPlane(mesh.frames[k], ray)) {
          const Eigen::Vector2d& p = mesh.positions[v];
          std::ostringstream message;
          message << where << ": frames[" << k << "]: the ray at output pixel (" << p.x() << ", "
                  << p.y() << ") makes "
                  << std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / std::numbers::pi
                  << " degrees with this frame's normal (at most " << kMaxRayAngleDeg
                  << " allowed): give the columns there a frame that faces their rays";
          throw InputError(message.str());
        }
      }
    }
  }

  // Re-blends `vertices` (all of them if empty and `all`).
  void Blend(const std::vector<int>& vertices) {
    std::vector<std::vector<Eigen::Vector2d>> polygons;
    for (size_t f = 0; f < fragments.size(); ++f) polygons.push_back(PlacedPolygon(f));
    const OverlapGeometry geometry(std::move(polygons));
    // cover[v] = the fragments covering v with their rays, in layout order.
    std::vector<std::vector<std::pair<int, const Eigen::Vector4d*>>> cover(vertices.size());
    std::vector<int> slot(mesh.vertices.size(), -1);
    for (size_t k = 0; k < vertices.size(); ++k) slot[vertices[k]] = static_cast<int>(k);
    for (size_t f = 0; f < fragments.size(); ++f) {
      for (const auto& [v, stuv] : contributions[f]) {
        if (slot[v] >= 0) cover[slot[v]].push_back({static_cast<int>(f), &stuv});
      }
    }
    tbb::parallel_for(size_t{0}, vertices.size(), [&](size_t k) {
      VertexRay& vertex = mesh.vertices[vertices[k]];
      const auto& list = cover[k];
      vertex = VertexRay{};
      if (list.empty()) return;
      vertex.covered = true;
      if (list.size() == 1) {
        vertex.stuv = *list[0].second;
        vertex.single_fragment = list[0].first;
        return;
      }
      std::vector<double> distances;
      for (const auto& [f, stuv] : list) {
        distances.push_back(geometry.DistanceToExclusive(f, mesh.positions[vertices[k]]));
      }
      const std::vector<double> weights = BlendWeights(distances);
      int nonzero = 0;
      size_t last = 0;
      for (size_t i = 0; i < list.size(); ++i) {
        vertex.stuv += weights[i] * *list[i].second;
        if (weights[i] > 0) {
          ++nonzero;
          last = i;
        }
      }
      if (nonzero == 1) {  // exactly that fragment's ray, not a rounded sum
        vertex.stuv = *list[last].second;
        vertex.single_fragment = list[last].first;
      }
    });
    CheckFrames(vertices);
    stats.reblended_vertices = static_cast<int64_t>(vertices.size());
    stats.covered_vertices = 0;
    stats.blended_vertices = 0;
    std::vector<int> count(mesh.vertices.size(), 0);
    for (const auto& list : contributions) {
      for (const auto& entry : list) ++count[entry.first];
    }
    for (size_t v = 0; v < count.size(); ++v) {
      stats.covered_vertices += count[v] > 0;
      stats.blended_vertices += count[v] > 1;
    }
  }
};

MeshBuilder::MeshBuilder(const Layout& layout, const calib::Sequence& sequence)
    : impl_(std::make_unique<Impl>()) {
  ValidateLayout(layout);
  Impl& m = *impl_;
  m.where = layout.where;
  m.adaptive = layout.adaptive_cells;
  const int cell_px = m.adaptive ? m.adaptive->min_px : layout.cell_px;
  for (size_t f = 0; f < layout.fragments.size(); ++f) {
    m.fragments.push_back(ResolveFragment(layout, f, sequence));
  }
  if (layout.frames.empty()) {
    m.mesh = MakeGrid(layout.width, layout.height, cell_px, ChooseFrame(layout, m.fragments));
  } else {
    std::vector<glc::TwoPlaneFrame> frames;
    for (const ColumnFrameSpec& spec : layout.frames) {
      frames.push_back(
          glc::MakeTwoPlaneFrame(spec.frame.normal, spec.frame.origin, spec.frame.spacing));
    }
    m.mesh = MakeGrid(layout.width, layout.height, cell_px, frames.front());
    m.mesh.frames = std::move(frames);
    // A cell column's frame: the interval holding its centre (the last one closed).
    for (int i = 0; i < m.mesh.cells_x; ++i) {
      const double centre = 0.5 * (m.mesh.positions[VertexIndex(m.mesh, i, 0)].x() +
                                   m.mesh.positions[VertexIndex(m.mesh, i + 1, 0)].x());
      int k = 0;
      while (k + 1 < static_cast<int>(layout.frames.size()) && centre >= layout.frames[k].x_end)
        ++k;
      m.mesh.column_frame.push_back(k);
    }
  }
  const size_t frame_count = std::max<size_t>(1, m.mesh.frames.size());
  for (size_t f = 0; f < m.fragments.size(); ++f) {
    m.rays.emplace_back(frame_count);
    if (m.mesh.frames.empty()) {
      m.rays[f][0] = std::make_unique<FragmentRays>(m.fragments[f], m.mesh.frame,
                                                    m.FragmentWhere(f) + ".source");
    }
    m.mesh.fragments.push_back({m.fragments[f].name, m.fragments[f].view_index,
                                m.fragments[f].camera, m.fragments[f].output_from_fragment});
    m.CheckInsideImage(f, m.PlacedPolygon(f));
  }
  for (size_t f = 0; f < m.fragments.size(); ++f) m.contributions.push_back(m.Evaluate(f));
  std::vector<int> all(m.mesh.vertices.size());
  for (size_t v = 0; v < all.size(); ++v) all[v] = static_cast<int>(v);
  m.Blend(all);
  m.Adapt();
}

MeshBuilder::~MeshBuilder() = default;
MeshBuilder::MeshBuilder(MeshBuilder&&) noexcept = default;
MeshBuilder& MeshBuilder::operator=(MeshBuilder&&) noexcept = default;

const RayMesh& MeshBuilder::mesh() const { return impl_->adaptive ? impl_->adapted : impl_->mesh; }
const CellAdaptation* MeshBuilder::adaptation() const {
  return impl_->adaptive ? &impl_->adaptation : nullptr;
}
const MeshStats& MeshBuilder::stats() const { return impl_->stats; }

void MeshBuilder::SetPlacement(size_t index, const Eigen::Affine2d& output_from_fragment) {
  Impl& m = *impl_;
  RAYSPACE_CHECK(index < m.fragments.size());
  const std::string where = m.FragmentWhere(index) + ".placement";
  const Eigen::Matrix<double, 2, 3> matrix = output_from_fragment.matrix().topRows<2>();
  if (!matrix.allFinite()) throw InputError(where + ": non-finite number (NaN or inf)");
  const double det = matrix.leftCols<2>().determinant();
  if (!(std::abs(det) > 1e-12 * std::max(matrix.leftCols<2>().squaredNorm(), 1e-300))) {
    throw InputError(where + ": singular transform");
  }
  Fragment& fragment = m.fragments[index];
  const Eigen::Affine2d old_placement = fragment.output_from_fragment;
  const auto old_polygon = m.PlacedPolygon(index);
  fragment.output_from_fragment = output_from_fragment;
  const auto new_polygon = m.PlacedPolygon(index);
  std::vector<std::pair<int, Eigen::Vector4d>> fresh;
  try {
    m.CheckInsideImage(index, new_polygon);
    fresh = m.Evaluate(index);
  } catch (...) {
    fragment.output_from_fragment = old_placement;
    throw;
  }
  // Fragments whose exclusive part may change: those whose bounding box meets the
  // moved fragment's old or new one.
  Eigen::AlignedBox2d moved;
  for (const auto& p : old_polygon) moved.extend(p);
  for (const auto& p : new_polygon) moved.extend(p);
  std::vector<char> affected(m.fragments.size(), 0);
  affected[index] = 1;
  for (size_t g = 0; g < m.fragments.size(); ++g) {
    Eigen::AlignedBox2d box;
    for (const auto& p : m.PlacedPolygon(g)) box.extend(p);
    if (box.intersects(moved)) affected[g] = 1;
  }
  // Vertices to re-blend: the moved fragment's old and new ones, and vertices
  // covered by two or more fragments one of which is affected.
  std::set<int> reblend;
  for (const auto& entry : m.contributions[index]) reblend.insert(entry.first);
  m.contributions[index] = std::move(fresh);
  for (const auto& entry : m.contributions[index]) reblend.insert(entry.first);
  std::vector<int> count(m.mesh.vertices.size(), 0), any_affected(m.mesh.vertices.size(), 0);
  for (size_t g = 0; g < m.fragments.size(); ++g) {
    for (const auto& entry : m.contributions[g]) {
      ++count[entry.first];
      if (affected[g]) any_affected[entry.first] = 1;
    }
  }
  for (size_t v = 0; v < count.size(); ++v) {
    if (count[v] >= 2 && any_affected[v]) reblend.insert(static_cast<int>(v));
  }
  m.mesh.fragments[index].output_from_fragment = output_from_fragment;
  m.Blend(std::vector<int>(reblend.begin(), reblend.end()));
  m.Adapt();
}

RayMesh BuildMesh(const Layout& layout, const calib::Sequence& sequence) {
  return MeshBuilder(layout, sequence).mesh();
}

}  // namespace rayspace::mosaic

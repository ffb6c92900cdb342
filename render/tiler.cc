#include "render/tiler.h"

#include <OpenImageIO/imageio.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "base/error.h"
#include "io/atomic_file.h"
#include "io/progress.h"
#include "render/copy_path.h"
#include "render/ray_span.h"
#include "render/strip_writer.h"

namespace rayspace::render {
namespace {

using Matrix63 = Eigen::Matrix<double, 6, 3>;
using Matrix23 = Eigen::Matrix<double, 2, 3>;

// What the tiler needs per triangle, computed once per render.
struct TriangleJob {
  enum Kind : uint8_t { kUncovered, kRay, kCopy } kind = kUncovered;
  // kRay: (origin, direction) world = world_ray * q / denominator . q, q = (x, y, 1)
  // (denominator = (0, 0, 1) without sampling weights).
  Matrix63 world_ray;
  Eigen::RowVector3d denominator = Eigen::RowVector3d(0, 0, 1);
  Matrix23 source;    // kCopy: source-view pixel = source * (x, y, 1)
  int fragment = -1;  // kCopy
  double level = 0;   // kCopy: the mip level of its samples (CopyMipLevel)
  Matrix23 corners;   // kRay: the triangle's vertices (output pixels, columns)
};

// Jobs for triangles [first, last) (a strip's cell rows: memory stays bounded
// by the strip, not the mesh).
// `spacing`: output pixels between samples (1 / supersampling).
std::vector<TriangleJob> PrepareTriangles(const mosaic::RayMesh& mesh, bool allow_copy,
                                          const std::vector<double>& weights, double spacing,
                                          size_t first, size_t last) {
  // FromTwoPlane is affine in (s,t,u,v): world = A stuv + b, per mesh frame
  // (several for a mosaic over several frames; each triangle uses its own).
  const size_t frame_count = std::max<size_t>(1, mesh.frames.size());
  std::vector<Eigen::Matrix<double, 6, 4>> affine(frame_count);
  std::vector<Eigen::Matrix<double, 6, 1>> offset(frame_count);
  for (size_t f = 0; f < frame_count; ++f) {
    const glc::TwoPlaneFrame& frame = mosaic::FrameAt(mesh, static_cast<int>(f));
    const glc::Ray zero = glc::FromTwoPlane(frame, Eigen::Vector4d::Zero());
    offset[f] << zero.origin, zero.direction;
    for (int k = 0; k < 4; ++k) {
      const glc::Ray ray = glc::FromTwoPlane(frame, Eigen::Vector4d::Unit(k));
      affine[f].col(k) << ray.origin, ray.direction;
      affine[f].col(k) -= offset[f];
    }
  }
  // A copy triangle's source map and mip level are its fragment's: once per fragment.
  struct FragmentCopy {
    Matrix23 source;
    double level = 0;
  };
  std::vector<FragmentCopy> fragment_copy(allow_copy ? mesh.fragments.size() : 0);
  for (size_t f = 0; f < fragment_copy.size(); ++f) {
    if (mesh.fragments[f].view_index < 0) continue;
    fragment_copy[f].source =
        mesh.fragments[f].output_from_fragment.inverse().matrix().topRows<2>();
    fragment_copy[f].level = CopyMipLevel(fragment_copy[f].source, spacing);
  }
  std::vector<TriangleJob> jobs(last - first);
  tbb::parallel_for(first, last, [&](size_t t) {
    const auto& tri = mesh.triangles[t];
    TriangleJob& job = jobs[t - first];
    if (!mesh.vertices[tri[0]].covered || !mesh.vertices[tri[1]].covered ||
        !mesh.vertices[tri[2]].covered) {
      return;
    }
    const int copy = allow_copy ? mosaic::CopyFragment(mesh, static_cast<int>(t)) : -1;
    if (copy >= 0) {
      job.kind = TriangleJob::kCopy;
      job.fragment = copy;
      job.source = fragment_copy[copy].source;
      job.level = fragment_copy[copy].level;
      return;
    }
    // FromTwoPlane is affine in (s,t,u,v), and (s,t,u,v) is affine in the pixel
    // within the triangle, so the world ray is too: fit it at the three vertices.
    job.kind = TriangleJob::kRay;
    for (int k = 0; k < 3; ++k) job.corners.col(k) = mesh.positions[tri[k]];
    const int frame = mosaic::TriangleFrameIndex(mesh, static_cast<int>(t));
    const Eigen::Matrix<double, 4, 3> vertex_rays =
        mosaic::TriangleVertexRays(mesh, static_cast<int>(t), frame);
    if (!weights.empty()) {
      // stuv(q) = (R W B q) / (w^T B q) with B the barycentric map.
      const Eigen::Matrix3d barycentric = mosaic::TriangleBarycentricMap(mesh, static_cast<int>(t));
      Eigen::Matrix<double, 4, 3> stuv;
      Eigen::Vector3d w;
      for (int k = 0; k < 3; ++k) {
        stuv.col(k) = vertex_rays.col(k);
        w[k] = weights[tri[k]];
      }
      const Eigen::Matrix<double, 4, 3> numerator = stuv * w.asDiagonal() * barycentric;
      job.denominator = w.transpose() * barycentric;
      job.world_ray = affine[frame] * numerator + offset[frame] * job.denominator;
      return;
    }
    Matrix63 rays;
    for (int k = 0; k < 3; ++k) {
      const glc::Ray ray = glc::FromTwoPlane(mosaic::FrameAt(mesh, frame), vertex_rays.col(k));
      rays.col(k) << ray.origin, ray.direction;
    }
    job.world_ray = rays * mosaic::TriangleBarycentricMap(mesh, static_cast<int>(t));
  });
  return jobs;
}

// Per-thread buffers reused from tile to tile (allocation and page faults of
// fresh per-tile vectors cost more than the rasterisation itself).
struct TileScratch {
  // Per sample: -1 uncovered, 0 ray, 1 copy, 2 copy written straight to the
  // output (supersampling 1).
  std::vector<int8_t> kind;
  std::vector<scene::RaySample> values;  // per sample: its answer (covered samples)
  std::vector<int> column_cell;          // per sample column: grid cell column i
  std::vector<int> column_sample;        // per sample column k: (k / n) n^2 + k % n
  std::vector<double> column_fraction;   // per sample column: (x - x_i) / w_i
  std::vector<int> column_cell_end;      // per sample column: the first column of the next cell
  std::vector<glc::Ray> ray_batch;
  std::vector<int> ray_sample;  // sample of each ray in ray_batch
  std::vector<scene::RaySample> ray_out;
  std::vector<RaySpan> spans;     // RaySpanSource: the ray runs
  std::vector<int> span_sample;   // sample of each of their rays
  std::vector<float*> span_rows;  // supersampling 1: each span's first output pixel
  std::vector<std::vector<Eigen::Vector2d>> group_pixels;  // generic ViewSampler
  std::vector<std::vector<int>> group_sample;
  std::vector<scene::RaySample> group_out;
  PinnedFragments images;  // fragment -> pinned image
};

constexpr int8_t kDirectCopy = 2;
constexpr int8_t kDirectRay = 3;  // supersampling 1: a span's sample written straight to the output

// The exported rays of tile [x0,x1) x [y0,y1) (RenderResult::rays).
void ExportTileRays(const mosaic::RayMesh& mesh, const std::vector<TriangleJob>& jobs, int first,
                    int x0, int x1, int y0, int y1, int row_begin, cv::Mat* rays) {
  const int tw = x1 - x0, th = y1 - y0;
  for (int py = 0; py < th; ++py) {
    const double y = y0 + py;
    float* out = rays->ptr<float>(y0 + py - row_begin);
    for (int px = 0; px < tw; ++px) {
      const double x = x0 + px;
      const TriangleJob& job = jobs[mosaic::TriangleAt(mesh, x, y) - first];
      float* o = out + 6 * (x0 + px);
      std::fill(o, o + 6, 0.0f);
      std::optional<glc::Ray> ray;
      if (job.kind == TriangleJob::kRay) {
        const Eigen::Vector3d q(x, y, 1.0);
        const Eigen::Matrix<double, 6, 1> value = job.world_ray * q / job.denominator.dot(q);
        ray = glc::Ray{value.head<3>(), value.tail<3>()};
      } else if (job.kind == TriangleJob::kCopy) {
        ray = calib::TryPixelToRay(mesh.fragments[job.fragment].camera,
                                   job.source * Eigen::Vector3d(x, y, 1.0));
      }
      if (!ray || ray->direction.norm() == 0) continue;
      const Eigen::Vector3d d = ray->direction.normalized();
      for (int c = 0; c < 3; ++c) {
        o[c] = static_cast<float>(ray->origin[c]);
        o[3 + c] = static_cast<float>(d[c]);
      }
    }
  }
}

// Renders one tile [x0,x1) x [y0,y1) (absolute output rows) into rgba/rays rows
// offset by `row_begin`.
void RenderTile(const mosaic::RayMesh& mesh, const std::vector<TriangleJob>& jobs, int first,
                const scene::RadianceSource& source, const RaySpanSource* span_source,
                const ViewSampler* sampler, const RenderOptions& options, int x0, int x1, int y0,
                int y1, int row_begin, cv::Mat* rgba, cv::Mat* rays, cv::Mat* coverage,
                RenderStats* stats) {
  const int n = options.supersampling;
  const int tw = x1 - x0, th = y1 - y0;
  const int samples_per_pixel = n * n;
  const size_t sample_count = static_cast<size_t>(tw) * th * samples_per_pixel;
  thread_local TileScratch scratch;
  std::vector<int8_t>& kind = scratch.kind;
  kind.assign(sample_count, -1);
  std::vector<scene::RaySample>& values = scratch.values;
  if (values.size() < sample_count) values.resize(sample_count);
  std::vector<glc::Ray>& ray_batch = scratch.ray_batch;
  ray_batch.clear();
  std::vector<int>& ray_sample = scratch.ray_sample;
  ray_sample.clear();
  std::vector<RaySpan>& spans = scratch.spans;
  spans.clear();
  // Supersampling 1: per span, its first sample and its first output pixel.
  std::vector<int>& span_sample = scratch.span_sample;
  span_sample.clear();
  std::vector<float*>& span_rows = scratch.span_rows;
  span_rows.clear();
  size_t span_samples = 0;
  std::map<int, int> group_of_fragment;  // fragment -> view group (ordered: deterministic)
  std::vector<int> group_fragment;
  auto& group_pixels = scratch.group_pixels;
  auto& group_sample = scratch.group_sample;
  for (auto& pixels : group_pixels) pixels.clear();
  for (auto& samples : group_sample) samples.clear();
  size_t groups = 0;  // group_pixels[0, groups) are in use
  // Views whose image the sampler can pin are read directly (pinned for the
  // tile); the others through SampleView, one call per view.
  PinnedFragments& images = scratch.images;
  images.Clear();
  const bool copy_via_sampler = sampler != nullptr;
  const bool weighted = !options.sampling_weights.empty();
  int64_t view_samples = 0;
  int64_t direct_copy_pixels = 0;  // supersampling 1: pixels written by CopyRow below
  const Eigen::Vector3f uncovered_rgb =
      options.uncovered_transparent ? Eigen::Vector3f::Zero() : options.uncovered_rgb;
  const float uncovered_alpha = options.uncovered_transparent ? 0.0f : 1.0f;
  // A copied sample outside its view, in the output (what the mean below gives
  // for one sample of alpha 0).
  const cv::Vec4f copy_outside(uncovered_alpha * uncovered_rgb.x(),
                               uncovered_alpha * uncovered_rgb.y(),
                               uncovered_alpha * uncovered_rgb.z(), uncovered_alpha);

  // TriangleAt, split into its x part (per sample column, the same for every
  // row of the tile) and its y part (per sub-row): the same expressions, so the
  // same triangles.
  // (Built on first use: a tile copied whole from one fragment needs none.)
  const int columns = tw * n;
  auto sample_column_x = [&](int k) { return x0 + (k + 0.5) / n - 0.5; };
  const int* column_cell = nullptr;
  const int* column_sample = nullptr;
  const double* column_fraction = nullptr;
  const int* column_cell_end = nullptr;
  auto build_columns = [&] {
    scratch.column_cell.resize(columns);
    scratch.column_sample.resize(columns);
    scratch.column_fraction.resize(columns);
    for (int k = 0, pixel = 0, sub = 0; k < columns; ++k) {  // k = pixel n + sub
      const double x = sample_column_x(k);
      const int i = mosaic::CellColumnAt(mesh, x);
      const double w = mesh.column_x[i + 1] - mesh.column_x[i];
      scratch.column_cell[k] = i;
      scratch.column_sample[k] = pixel * samples_per_pixel + sub;
      if (++sub == n) {
        sub = 0;
        ++pixel;
      }
      scratch.column_fraction[k] = (x - mesh.column_x[i]) / w;
    }
    column_cell = scratch.column_cell.data();
    column_sample = scratch.column_sample.data();
    column_fraction = scratch.column_fraction.data();
    scratch.column_cell_end.resize(columns);
    for (int k = columns - 1; k >= 0; --k) {
      const bool last = k == columns - 1 || column_cell[k + 1] != column_cell[k];
      scratch.column_cell_end[k] = last ? k + 1 : scratch.column_cell_end[k + 1];
    }
    column_cell_end = scratch.column_cell_end.data();
  };
  auto cell_row = [&](double y) { return mosaic::CellRowAt(mesh, y); };

  // The triangle of sample column k in the (sub-)row at y: TriangleAt's y part
  // once per row.
  struct RowTriangles {
    int first_triangle;
    double fraction;
  };
  auto row_triangles = [&](double y) {
    const int j = cell_row(y);
    const double h = mesh.row_y[j + 1] - mesh.row_y[j];
    return RowTriangles{2 * j * mesh.cells_x, (y - mesh.row_y[j]) / h};
  };
  auto triangle_in_row = [&](const RowTriangles& row, int k) {
    return row.first_triangle + 2 * column_cell[k] + (row.fraction <= column_fraction[k] ? 0 : 1);
  };

  // Supersampling 1, every triangle the tile's pixels fall in copied from a
  // pinned image or uncovered: each row's runs written straight to the output,
  // what the general walk below writes (CopyRow per copied run, the uncovered
  // colour per uncovered pixel). A run spans neighbouring triangles copied from
  // one fragment with one placement (one affine warp: CopyRow's pixels depend
  // on the map and the pixel alone); where every triangle is such, a row is one
  // CopyRow.
  if (n == 1 && copy_via_sampler) {
    const int j0 = cell_row(y0), j1 = cell_row(y1 - 1);
    const int i0 = mosaic::CellColumnAt(mesh, sample_column_x(0));
    const int i1 = mosaic::CellColumnAt(mesh, sample_column_x(columns - 1));
    const TriangleJob* single = &jobs[2 * (j0 * mesh.cells_x + i0) - first];
    bool direct = true;
    for (int j = j0; j <= j1 && direct; ++j) {
      for (int t = 2 * (j * mesh.cells_x + i0); t <= 2 * (j * mesh.cells_x + i1) + 1; ++t) {
        const TriangleJob& job = jobs[t - first];
        if (job.kind == TriangleJob::kRay ||
            (job.kind == TriangleJob::kCopy &&
             images.Get(mesh, *sampler, job.fragment) == nullptr)) {
          direct = false;
          break;
        }
        if (single != nullptr &&
            (job.kind != TriangleJob::kCopy || job.fragment != single->fragment ||
             job.source != single->source)) {
          single = nullptr;
        }
      }
    }
    if (direct) {
      // An uncovered pixel: what the mean below gives for one uncovered sample.
      const cv::Vec4f uncovered(0.0f + uncovered_alpha * uncovered_rgb.x(),
                                0.0f + uncovered_alpha * uncovered_rgb.y(),
                                0.0f + uncovered_alpha * uncovered_rgb.z(), 0.0f + uncovered_alpha);
      int64_t copied = 0;
      auto same_warp = [](const TriangleJob& a, const TriangleJob& b) {
        return a.kind == b.kind &&
               (a.kind != TriangleJob::kCopy || (a.fragment == b.fragment && a.source == b.source));
      };
      if (single == nullptr) build_columns();
      // Every triangle copied from `single`'s fragment with its placement: a row
      // is one CopyRow (the triangles' jobs agree in all CopyRow reads).
      const PinnedViewImage* single_image =
          single != nullptr ? images.Get(mesh, *sampler, single->fragment) : nullptr;
      for (int py = 0; py < th; ++py) {
        const double y = y0 + py;
        cv::Vec4f* out = rgba->ptr<cv::Vec4f>(y0 + py - row_begin) + x0;
        cv::Vec2f* out_coverage =
            coverage != nullptr ? coverage->ptr<cv::Vec2f>(y0 + py - row_begin) + x0 : nullptr;
        if (single != nullptr) {
          CopyRow(*single_image, single->source, y, x0, x1, copy_outside, out, single->level);
          if (out_coverage != nullptr) {
            for (int k = 0; k < columns; ++k) out_coverage[k] = cv::Vec2f(1.0f, out[k][3]);
          }
          copied += columns;
          continue;
        }
        const RowTriangles row = row_triangles(y);
        for (int begin = 0, end; begin < columns; begin = end) {
          int triangle = triangle_in_row(row, begin);
          const TriangleJob& job = jobs[triangle - first];
          for (end = begin + 1; end < columns; ++end) {
            const int next = triangle_in_row(row, end);
            if (next == triangle) continue;
            if (!same_warp(job, jobs[next - first])) break;
            triangle = next;
          }
          if (job.kind == TriangleJob::kUncovered) {
            std::fill(out + begin, out + end, uncovered);
            if (out_coverage != nullptr) {
              std::fill(out_coverage + begin, out_coverage + end, cv::Vec2f(0.0f, 0.0f));
            }
            continue;
          }
          CopyRow(*images.Get(mesh, *sampler, job.fragment), job.source, y, x0 + begin, x0 + end,
                  copy_outside, out + begin, job.level);
          if (out_coverage != nullptr) {
            for (int k = begin; k < end; ++k) out_coverage[k] = cv::Vec2f(1.0f, out[k][3]);
          }
          copied += end - begin;
        }
      }
      images.Clear();
      const int64_t pixels = static_cast<int64_t>(tw) * th;
      stats->pixels += pixels;
      stats->copy_pixels += copied;
      stats->uncovered_pixels += pixels - copied;
      stats->view_samples += copied;
      if (rays != nullptr) ExportTileRays(mesh, jobs, first, x0, x1, y0, y1, row_begin, rays);
      return;
    }
  }

  if (column_cell == nullptr) build_columns();
  for (int py = 0; py < th; ++py) {
    for (int sy = 0; sy < n; ++sy) {
      const double y = y0 + py + (sy + 0.5) / n - 0.5;
      const RowTriangles row = row_triangles(y);
      auto triangle_at = [&](int k) { return triangle_in_row(row, k); };
      const size_t row_sample = static_cast<size_t>(py) * tw * samples_per_pixel + sy * n;
      auto sample_at = [&](int k) { return row_sample + column_sample[k]; };
      const double step = 1.0 / n;
      // Walk the sub-row in runs of samples of one triangle, left to right,
      // stepping the triangle's affine maps within a run. Within a cell the
      // column fraction grows with the column, so its first triangle (odd:
      // fraction above the row's) gives way to the second at most once: the
      // run ends there (a binary search) or at the cell's end.
      for (int begin = 0, end; begin < columns; begin = end) {
        const int triangle = triangle_at(begin);
        end = column_cell_end[begin];
        if (triangle % 2 == 1) {
          for (int low = begin + 1; low < end;) {  // first column of the second triangle
            const int mid = low + (end - low) / 2;
            if (row.fraction <= column_fraction[mid]) {
              end = mid;
            } else {
              low = mid + 1;
            }
          }
        }
        const TriangleJob& job = jobs[triangle - first];
        if (job.kind == TriangleJob::kUncovered) continue;
        if (job.kind == TriangleJob::kRay && span_source != nullptr) {
          spans.push_back({job.world_ray, job.denominator, sample_column_x(begin), y, step,
                           end - begin, triangle, job.corners});
          if (n == 1) {  // one entry per span: its samples are consecutive
            std::fill(kind.begin() + sample_at(begin), kind.begin() + sample_at(end - 1) + 1,
                      kDirectRay);
            span_sample.push_back(static_cast<int>(sample_at(begin)));
            span_rows.push_back(&rgba->ptr<cv::Vec4f>(y0 + py - row_begin)[x0 + begin][0]);
            span_samples += end - begin;
            continue;
          }
          for (int k = begin; k < end; ++k) {
            const size_t sample = sample_at(k);
            kind[sample] = 0;
            span_sample.push_back(static_cast<int>(sample));
          }
          span_samples += end - begin;
          continue;
        }
        if (job.kind == TriangleJob::kRay) {
          Eigen::Matrix<double, 6, 1> ray_value =
              job.world_ray * Eigen::Vector3d(sample_column_x(begin), y, 1.0);
          double ray_denominator =
              job.denominator.dot(Eigen::Vector3d(sample_column_x(begin), y, 1.0));
          for (int k = begin; k < end; ++k) {
            if (k > begin) {
              ray_value += step * job.world_ray.col(0);
              ray_denominator += step * job.denominator[0];
            }
            const size_t sample = sample_at(k);
            kind[sample] = 0;
            ray_sample.push_back(static_cast<int>(sample));
            if (weighted) {
              const Eigen::Matrix<double, 6, 1> ray = ray_value / ray_denominator;
              ray_batch.push_back({ray.head<3>(), ray.tail<3>()});
            } else {
              ray_batch.push_back({ray_value.head<3>(), ray_value.tail<3>()});
            }
          }
          continue;
        }
        const PinnedViewImage* image =
            copy_via_sampler ? images.Get(mesh, *sampler, job.fragment) : nullptr;
        if (image != nullptr && n == 1) {
          // One affine warp of the pinned image, straight into the output row.
          cv::Vec4f* out = rgba->ptr<cv::Vec4f>(y0 + py - row_begin) + x0;
          CopyRow(*image, job.source, y, x0 + begin, x0 + end, copy_outside, out + begin,
                  job.level);
          std::fill(kind.begin() + sample_at(begin), kind.begin() + sample_at(end - 1) + 1,
                    kDirectCopy);
          view_samples += end - begin;
          direct_copy_pixels += end - begin;
          continue;
        }
        int current_group = -1;  // view group of this copy triangle (generic ViewSampler)
        if (image == nullptr && copy_via_sampler) {
          auto [it, inserted] =
              group_of_fragment.try_emplace(job.fragment, static_cast<int>(group_fragment.size()));
          if (inserted) {
            group_fragment.push_back(job.fragment);
            if (groups == group_pixels.size()) {
              group_pixels.emplace_back();
              group_sample.emplace_back();
            }
            ++groups;
          }
          current_group = it->second;
        }
        std::optional<MipBlend> mip;  // the pinned image's mip levels at the run's footprint
        if (image != nullptr && image->pyramid != nullptr && job.level > 0) {
          mip = BlendFor(*image->pyramid, job.level);
        }
        Eigen::Vector2d source_value = job.source * Eigen::Vector3d(sample_column_x(begin), y, 1.0);
        for (int k = begin; k < end; ++k) {
          if (k > begin) source_value += step * job.source.col(0);
          const size_t sample = sample_at(k);
          if (image != nullptr) {
            values[sample] =
                CopySample(*image, source_value.x(), source_value.y(), mip ? &*mip : nullptr);
            kind[sample] = 1;
            ++view_samples;
          } else if (copy_via_sampler) {
            kind[sample] = 1;
            group_pixels[current_group].push_back(source_value);
            group_sample[current_group].push_back(static_cast<int>(sample));
          } else {
            // No view images: look up the view's exact rays (what the copy would show).
            const auto ray =
                calib::TryPixelToRay(mesh.fragments[job.fragment].camera, source_value);
            if (!ray) continue;
            kind[sample] = 0;
            ray_sample.push_back(static_cast<int>(sample));
            ray_batch.push_back(*ray);
          }
        }
      }
    }
  }
  images.Clear();  // unpin

  std::vector<scene::RaySample>& ray_out = scratch.ray_out;
  ray_out.resize(ray_batch.size());
  if (!ray_batch.empty()) source.Sample(ray_batch, ray_out);
  for (size_t r = 0; r < ray_batch.size(); ++r) values[ray_sample[r]] = ray_out[r];
  // One covered sample into a pixel's sums (the mean below; the direct spans).
  // An opaque background colour also fills what the source does not see (alpha
  // < 1, e.g. sky rays a light field finds no surface for), so an opaque layout
  // renders opaque everywhere; associated alpha.
  auto add_answer = [&](const scene::RaySample& answer, Eigen::Vector3f& rgb, float& alpha,
                        float& seen) {
    rgb += answer.alpha * answer.rgb + (1.0f - answer.alpha) * uncovered_alpha * uncovered_rgb;
    alpha += answer.alpha + (1.0f - answer.alpha) * uncovered_alpha;
    seen += answer.alpha;
  };
  int64_t direct_ray_pixels = 0, direct_unseen_pixels = 0;
  if (!spans.empty() && n == 1) {
    // The answers' associated-alpha RGBA straight into the output rows, then
    // what the mean below gives for one sample of that answer (1.0f / 1 = 1, and
    // 0 + a rgb: the same bits), the background added where alpha < 1.
    const bool opaque = span_source->SampleSpansRgba(spans, span_rows);
    const bool finite_background = uncovered_rgb.allFinite() && std::isfinite(uncovered_alpha);
    // Every answer opaque: the rows stand as written (the loop below would keep
    // each pixel), only counted.
    const bool as_written = opaque && finite_background && coverage == nullptr;
    for (size_t s = 0; s < spans.size() && as_written; ++s) direct_ray_pixels += spans[s].count;
    for (size_t s = 0; s < spans.size() && !as_written; ++s) {
      const int sample = span_sample[s];
      const int py = sample / tw, px = sample % tw;
      cv::Vec4f* out = rgba->ptr<cv::Vec4f>(y0 + py - row_begin) + x0 + px;
      cv::Vec2f* out_coverage =
          coverage != nullptr ? coverage->ptr<cv::Vec2f>(y0 + py - row_begin) + x0 + px : nullptr;
      for (int i = 0; i < spans[s].count; ++i) {
        cv::Vec4f& pixel = out[i];
        const float seen = pixel[3];
        if (seen == 1.0f && finite_background) {  // opaque: as written (+ 0 x background)
          if (out_coverage != nullptr) out_coverage[i] = cv::Vec2f(1.0f, 1.0f);
          continue;
        }
        const float rest = (1.0f - seen) * uncovered_alpha;
        for (int c = 0; c < 3; ++c) pixel[c] = 0.0f + (pixel[c] + rest * uncovered_rgb[c]);
        pixel[3] = 0.0f + (seen + rest);
        if (out_coverage != nullptr) out_coverage[i] = cv::Vec2f(1.0f, 0.0f + seen);
        if (seen == 0) ++direct_unseen_pixels;
      }
      direct_ray_pixels += spans[s].count;
    }
  } else if (!spans.empty()) {
    ray_out.resize(span_samples);
    span_source->SampleSpans(spans, ray_out);
    for (size_t r = 0; r < span_sample.size(); ++r) values[span_sample[r]] = ray_out[r];
  }
  std::vector<scene::RaySample>& group_out = scratch.group_out;
  for (size_t g = 0; g < groups; ++g) {
    group_out.resize(group_pixels[g].size());
    sampler->SampleView(mesh.fragments[group_fragment[g]].view_index, group_pixels[g], group_out);
    for (size_t i = 0; i < group_out.size(); ++i) values[group_sample[g][i]] = group_out[i];
    view_samples += static_cast<int64_t>(group_pixels[g].size());
  }
  stats->view_samples += view_samples;
  stats->rays_sampled += static_cast<int64_t>(ray_batch.size() + span_samples);

  const float inverse_count = 1.0f / static_cast<float>(samples_per_pixel);
  // Counted locally (kind is int8_t: stores through it may alias *stats).
  int64_t copy_pixels = 0, ray_pixels = direct_ray_pixels, uncovered_pixels = 0,
          unseen_pixels = direct_unseen_pixels;
  // Every pixel written straight to the output above (and no coverage to write):
  // nothing left but the count.
  const bool all_direct = coverage == nullptr &&
                          direct_copy_pixels + direct_ray_pixels == static_cast<int64_t>(tw) * th;
  if (all_direct) copy_pixels = direct_copy_pixels;
  for (int py = 0; py < th && !all_direct; ++py) {
    auto* out = rgba->ptr<cv::Vec4f>(y0 + py - row_begin);
    auto* out_coverage =
        coverage != nullptr ? coverage->ptr<cv::Vec2f>(y0 + py - row_begin) : nullptr;
    for (int px = 0; px < tw; ++px) {
      const size_t base = (static_cast<size_t>(py) * tw + px) * samples_per_pixel;
      if (kind[base] == kDirectCopy) {  // supersampling 1: written by CopyRow
        ++copy_pixels;
        if (out_coverage != nullptr) out_coverage[x0 + px] = cv::Vec2f(1.0f, out[x0 + px][3]);
        continue;
      }
      if (kind[base] == kDirectRay) continue;  // written (and counted) above
      Eigen::Vector3f rgb = Eigen::Vector3f::Zero();
      float alpha = 0, seen = 0;
      int covered = 0, copied = 0;
      for (int s = 0; s < samples_per_pixel; ++s) {
        const int8_t sample_kind = kind[base + s];
        if (sample_kind < 0) {
          rgb += uncovered_alpha * uncovered_rgb;
          alpha += uncovered_alpha;
          continue;
        }
        add_answer(values[base + s], rgb, alpha, seen);
        ++covered;
        copied += sample_kind;
      }
      out[x0 + px] = cv::Vec4f(rgb.x() * inverse_count, rgb.y() * inverse_count,
                               rgb.z() * inverse_count, alpha * inverse_count);
      if (out_coverage != nullptr) {
        out_coverage[x0 + px] = cv::Vec2f(covered * inverse_count, seen * inverse_count);
      }
      if (covered > 0 && seen == 0) ++unseen_pixels;
      if (covered == 0) {
        ++uncovered_pixels;
      } else if (copied == covered) {
        ++copy_pixels;
      } else {
        ++ray_pixels;
      }
    }
  }
  stats->pixels += static_cast<int64_t>(tw) * th;
  stats->copy_pixels += copy_pixels;
  stats->ray_pixels += ray_pixels;
  stats->uncovered_pixels += uncovered_pixels;
  stats->unseen_pixels += unseen_pixels;

  if (rays != nullptr) ExportTileRays(mesh, jobs, first, x0, x1, y0, y1, row_begin, rays);
}

void CheckOptions(const RenderOptions& options) {
  if (options.supersampling < 1 || options.supersampling > 16) {
    throw InputError("--samples: supersampling must be in 1..16, got " +
                     std::to_string(options.supersampling));
  }
  RAYSPACE_CHECK(options.tile_px >= 1 && options.strip_rows >= 1);
}

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

}  // namespace

RenderResult RenderRows(const mosaic::RayMesh& mesh, const scene::RadianceSource& source,
                        const ViewSampler* sampler, const RenderOptions& options, int row_begin,
                        int row_end) {
  CheckOptions(options);
  RAYSPACE_CHECK(0 <= row_begin && row_begin <= row_end && row_end <= mesh.height,
                 "rows " << row_begin << ".." << row_end << " of " << mesh.height);
  RAYSPACE_CHECK(mesh.width > 0 && mesh.height > 0 && !mesh.triangles.empty());
  RAYSPACE_CHECK(
      options.sampling_weights.empty() || options.sampling_weights.size() == mesh.vertices.size(),
      "sampling weights: " << options.sampling_weights.size() << " for " << mesh.vertices.size()
                           << " vertices");
  for (double w : options.sampling_weights) {
    RAYSPACE_CHECK(std::isfinite(w) && w > 0, "sampling weight " << w << " (must be > 0)");
  }
  // Cell rows that samples of rows [row_begin, row_end) can fall in (samples lie
  // within half a pixel of the pixel centres; TriangleAt clamps to the grid).
  const int cell_row_begin = mosaic::CellRowAt(mesh, row_begin - 0.5);
  const int cell_row_end =
      std::clamp(mosaic::CellRowAt(mesh, row_end - 0.5) + 1, cell_row_begin + 1, mesh.cells_y);
  const int first = 2 * cell_row_begin * mesh.cells_x;
  const int last = 2 * cell_row_end * mesh.cells_x;
  // A source that takes whole ray runs gets them (the same samples, faster).
  const auto* span_source = dynamic_cast<const RaySpanSource*>(&source);
  if (span_source != nullptr) span_source->BeginRender();
  const std::vector<TriangleJob> jobs =
      PrepareTriangles(mesh, options.use_copy_path, options.sampling_weights,
                       1.0 / options.supersampling, first, last);
  RenderResult result;
  const int rows = row_end - row_begin;
  // Every pixel is written by exactly one tile: no zero fill.
  result.rgba = cv::Mat(rows, mesh.width, CV_32FC4);
  if (options.export_rays) result.rays = cv::Mat(rows, mesh.width, CV_32FC(6), cv::Scalar::all(0));
  if (options.export_coverage) result.coverage = cv::Mat(rows, mesh.width, CV_32FC2);

  // Tiles aligned to absolute multiples of tile_px so that strips and whole
  // images split work identically (not needed for correctness: every pixel is a
  // pure function of the inputs).
  const int t = options.tile_px;
  const int tiles_x = (mesh.width + t - 1) / t;
  const int first_tile_row = row_begin / t;
  const int last_tile_row = rows == 0 ? first_tile_row : (row_end - 1) / t + 1;
  const int tile_rows = last_tile_row - first_tile_row;
  std::vector<RenderStats> tile_stats(static_cast<size_t>(tiles_x) * std::max(tile_rows, 0));
  io::Progress progress("render", static_cast<int64_t>(tile_stats.size()), options.quiet);
  tbb::parallel_for(size_t{0}, tile_stats.size(), [&](size_t tile) {
    const int tx = static_cast<int>(tile % tiles_x);
    const int ty = first_tile_row + static_cast<int>(tile / tiles_x);
    const int x0 = tx * t, x1 = std::min(mesh.width, x0 + t);
    const int y0 = std::max(row_begin, ty * t), y1 = std::min(row_end, ty * t + t);
    if (y0 < y1) {
      RenderTile(mesh, jobs, first, source, span_source, sampler, options, x0, x1, y0, y1,
                 row_begin, &result.rgba, options.export_rays ? &result.rays : nullptr,
                 options.export_coverage ? &result.coverage : nullptr, &tile_stats[tile]);
    }
    progress.Advance();
  });
  for (const RenderStats& s : tile_stats) result.stats += s;
  if (options.use_copy_path) {
    // (The jobs of a whole render are the mesh's triangles: counted there.)
    const bool whole = first == 0 && static_cast<size_t>(last) == mesh.triangles.size();
    result.stats.copy_triangles =
        whole ? std::count_if(jobs.begin(), jobs.end(),
                              [](const TriangleJob& job) { return job.kind == TriangleJob::kCopy; })
              : CountCopyTriangles(mesh);
  }
  return result;
}

RenderResult Render(const mosaic::RayMesh& mesh, const scene::RadianceSource& source,
                    const ViewSampler* sampler, const RenderOptions& options) {
  return RenderRows(mesh, source, sampler, options, 0, mesh.height);
}

void CheckRenderFiles(const RenderFiles& files) {
  const io::PixelType type = files.image_type.value_or(io::DefaultPixelTypeFor(files.image));
  const std::string extension = Lower(files.image.extension().string());
  if ((extension == ".png") && (type == io::PixelType::kHalf || type == io::PixelType::kFloat)) {
    throw InputError(files.image.string() + ": PNG files hold 8/16-bit integers, not float");
  }
  if (extension == ".jpg" || extension == ".jpeg") {
    throw InputError(files.image.string() + ": JPEG has no alpha channel; write PNG, TIFF or EXR");
  }
  if (!std::unique_ptr<OIIO::ImageOutput>(OIIO::ImageOutput::create(files.image.string()))) {
    throw InputError(files.image.string() + ": no image writer for the extension \"" + extension +
                     "\"");
  }
  if (files.rays) {
    const std::string rays_extension = Lower(files.rays->extension().string());
    if (rays_extension != ".exr" && rays_extension != ".npy") {
      throw InputError(files.rays->string() +
                       ": --export-rays writes a float EXR or a NumPy .npy; name it *.exr or "
                       "*.npy");
    }
  }
  if (files.band && extension != ".exr") {
    throw InputError(files.image.string() +
                     ": a part file is an OpenEXR (.exr), the format that keeps its data window");
  }
  RAYSPACE_CHECK(!(files.band && files.rays), "rays of a band are not written");
}

RenderStats RenderToFiles(const mosaic::RayMesh& mesh, const scene::RadianceSource& source,
                          const ViewSampler* sampler, const RenderOptions& options,
                          const RenderFiles& files) {
  CheckOptions(options);
  CheckRenderFiles(files);  // formats first, so that a bad name fails before any work
  const io::PixelType type = files.image_type.value_or(io::DefaultPixelTypeFor(files.image));
  RenderOptions strip_options = options;
  strip_options.export_rays = files.rays.has_value();
  strip_options.quiet = true;  // one bar over the strips instead
  const int row_begin = files.band ? files.band->y_begin : 0;
  const int row_end = files.band ? files.band->y_end : mesh.height;
  io::Progress progress("render", row_end - row_begin, options.quiet);
  RenderStats total;
  auto render_all = [&](const std::filesystem::path& image_tmp,
                        const std::filesystem::path* rays_tmp) {
    StripWriter image_writer, rays_writer;
    image_writer.Open(image_tmp, files.image.string(), mesh.width, mesh.height, 4, type,
                      files.band);
    if (rays_tmp) {
      rays_writer.Open(*rays_tmp, files.rays->string(), mesh.width, mesh.height, 6,
                       io::PixelType::kFloat, std::nullopt, kRayChannelNames);
    }
    for (int y = row_begin; y < row_end; y += options.strip_rows) {
      const int y1 = std::min(row_end, y + options.strip_rows);
      const RenderResult strip = RenderRows(mesh, source, sampler, strip_options, y, y1);
      image_writer.Write(y, y1, strip.rgba);
      if (rays_tmp) rays_writer.Write(y, y1, strip.rays);
      if (files.on_strip) files.on_strip(y, strip);
      progress.Advance(y1 - y);
      total += strip.stats;
      total.copy_triangles = strip.stats.copy_triangles;
    }
    image_writer.Close();
    if (rays_tmp) rays_writer.Close();
  };
  io::WriteFileAtomic(files.image, [&](const std::filesystem::path& image_tmp) {
    if (files.rays) {
      io::WriteFileAtomic(*files.rays, [&](const std::filesystem::path& rays_tmp) {
        render_all(image_tmp, &rays_tmp);
      });
    } else {
      render_all(image_tmp, nullptr);
    }
  });
  return total;
}

}  // namespace rayspace::render

#include "lightfield/light_field.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "base/error.h"
#include "io/image_io.h"
#include "lightfield/light_field_impl.h"

namespace rayspace::lightfield {
namespace {

// InputError unless the options and the sequence's views are as LightField's
// constructor documents (image headers are read to check their sizes).
void Validate(const calib::Sequence& sequence, const LightFieldOptions& options) {
  if (options.views < 1) {
    throw InputError("light field: views: expected 1 or more, got " +
                     std::to_string(options.views));
  }
  if (options.consensus_views < 0 || options.consensus_views > 16) {
    throw InputError("light field: consensus_views: expected 0 to 16, got " +
                     std::to_string(options.consensus_views));
  }
  if (!(options.consensus_tolerance > 0 && options.consensus_tolerance < 1)) {
    throw InputError("light field: consensus_tolerance: expected a fraction in (0, 1)");
  }
  if (options.cache_bytes == 0) throw InputError("light field: cache_bytes: expected > 0");
  if (!options.plane.point.allFinite() || !options.plane.normal.allFinite()) {
    throw InputError("light field: plane: expected finite numbers");
  }
  if (!(options.plane.normal.norm() > 1e-12))
    throw InputError("light field: plane.normal: zero vector");
  if (sequence.views.empty()) throw InputError("light field: sequence has no views");
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    const calib::View& view = sequence.views[i];
    const std::string where = "views[" + std::to_string(i) + "]";
    if (view.image.empty()) throw InputError("light field: " + where + ".image: missing");
    if (options.proxy == DepthProxy::kDepthMaps && !view.depth) {
      throw InputError("light field: " + where +
                       ".depth: missing (the depth-map proxy needs a depth map for every view)");
    }
    calib::ValidateCamera(view.camera, "light field: " + where);
    const io::ImageHeader header = io::ReadImageHeader(view.image);
    if (header.width != view.camera.width || header.height != view.camera.height) {
      throw InputError(view.image.string() + ": image is " + std::to_string(header.width) + "x" +
                       std::to_string(header.height) + ", " + where + " camera is " +
                       std::to_string(view.camera.width) + "x" +
                       std::to_string(view.camera.height));
    }
  }
}

}  // namespace

LightField::Impl::Impl(const calib::Sequence& sequence_in, const LightFieldOptions& options_in)
    : sequence(sequence_in),
      options(options_in),
      cache(sequence, options_in.cache_bytes,
            options_in.proxy == DepthProxy::kDepthMaps && options_in.fill_depth_holes) {
  options.plane.normal.normalize();
  for (const calib::View& view : sequence.views) geometry.push_back(FlattenCamera(view.camera));
  if (options.proxy == DepthProxy::kDepthMaps) {
    for (size_t i = 0; i < sequence.views.size(); ++i) {
      if (!sequence.views[i].confidence) exact_depth_views.push_back(static_cast<int>(i));
    }
    consensus = exact_depth_views.empty() && options.consensus_views > 0;
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const ViewGeometry& g : geometry) mean += g.center;
  mean /= static_cast<double>(geometry.size());
  double spread = 0;
  for (const ViewGeometry& g : geometry) spread += (g.center - mean).squaredNorm();
  spread = std::sqrt(spread / static_cast<double>(geometry.size()));
  view_spread = spread > 0 && std::isfinite(spread) ? spread : 1.0;
  footprints = FootprintGrid(sequence, options.plane);
}

void LightField::Impl::AddToTotals(int64_t unseen, const FallbackCounts& counts) const {
  if (unseen > 0) unseen_rays += unseen;
  if (counts.plane > 0) plane_fallbacks += counts.plane;
  if (counts.infinity > 0) infinity_rays += counts.infinity;
}

void LightField::Impl::CountBatch(std::span<const scene::RaySample> out,
                                  const FallbackCounts& counts) const {
  AddToTotals(
      std::count_if(out.begin(), out.end(), [](const scene::RaySample& s) { return s.alpha == 0; }),
      counts);
}

bool LightField::Impl::FinishRgba(std::span<const render::RaySpan> spans,
                                  std::span<const scene::RaySample> out,
                                  std::span<float* const> rgba, std::span<const uint8_t> written,
                                  const FallbackCounts& fallbacks,
                                  const RowTally* written_tally) const {
  int64_t unseen = 0, translucent = 0;
  if (written_tally != nullptr) {
    unseen = written_tally->unseen;
    translucent = written_tally->translucent;
  }
  size_t offset = 0;
  for (size_t s = 0; s < spans.size(); ++s) {
    float* row = rgba[s];
    if (written[s] && written_tally != nullptr) {
      offset += spans[s].count;
      continue;
    }
    for (int i = 0; i < spans[s].count; ++i) {
      if (!written[s]) render::RaySpanSource::WriteRgba(out[offset + i], row + 4 * i);
      unseen += row[4 * i + 3] == 0;
      translucent += row[4 * i + 3] != 1.0f;
    }
    offset += spans[s].count;
  }
  AddToTotals(unseen, fallbacks);
  return translucent == 0;
}

LightField::LightField(const calib::Sequence& sequence, const LightFieldOptions& options) {
  Validate(sequence, options);
  impl_ = std::make_unique<Impl>(sequence, options);
}

LightField::~LightField() = default;

void LightField::Sample(std::span<const glc::Ray> rays, std::span<scene::RaySample> out) const {
  RAYSPACE_CHECK(rays.size() == out.size(), rays.size() << " rays, " << out.size() << " samples");
  Pinned pinned;
  std::vector<Impl::Candidate> chosen;
  std::vector<double> weights;
  Impl::FallbackCounts fallbacks;
  for (size_t r = 0; r < rays.size(); ++r) {
    fallbacks.Add(impl_->Select(rays[r], pinned, chosen, weights));
    out[r] = impl_->Blend(pinned, chosen, weights);
  }
  impl_->CountBatch(out, fallbacks);
}

namespace {

size_t SampleCount(std::span<const render::RaySpan> spans) {
  size_t total = 0;
  for (const render::RaySpan& span : spans) total += static_cast<size_t>(span.count);
  return total;
}

}  // namespace

void LightField::SampleSpans(std::span<const render::RaySpan> spans,
                             std::span<scene::RaySample> out) const {
  const size_t total = SampleCount(spans);
  RAYSPACE_CHECK(total == out.size(), "spans hold " << total << " of " << out.size() << " samples");
  Pinned pinned;
  if (impl_->options.proxy == DepthProxy::kDepthMaps) {
    Impl::FallbackCounts fallbacks;
    impl_->DepthSpans(spans, pinned, out, fallbacks);
    impl_->CountBatch(out, fallbacks);
    return;
  }
  impl_->PlaneSpans(spans, pinned, out, {});
}

bool LightField::SampleSpansRgba(std::span<const render::RaySpan> spans,
                                 std::span<float* const> rgba) const {
  RAYSPACE_CHECK(rgba.size() == spans.size(), rgba.size()
                                                  << " rows for " << spans.size() << " spans");
  thread_local std::vector<scene::RaySample> answers;
  answers.resize(SampleCount(spans));
  Pinned pinned;
  if (impl_->options.proxy == DepthProxy::kDepthMaps) {
    thread_local std::vector<uint8_t> written;
    written.assign(spans.size(), 0);
    Impl::FallbackCounts fallbacks;
    impl_->DepthSpans(spans, pinned, answers, fallbacks, rgba, written);
    return impl_->FinishRgba(spans, answers, rgba, written, fallbacks);
  }
  return impl_->PlaneSpans(spans, pinned, answers, rgba);
}

void LightField::BeginRender() const {
  impl_->depth_vertices.Clear();
  impl_->plane_vertices.Clear();
}

void LightField::SampleView(size_t view_index, std::span<const Eigen::Vector2d> pixels,
                            std::span<scene::RaySample> out) const {
  RAYSPACE_CHECK(view_index < impl_->geometry.size(),
                 "view " << view_index << " of " << impl_->geometry.size());
  RAYSPACE_CHECK(pixels.size() == out.size());
  const BlockPtr block = impl_->cache.Acquire(static_cast<int>(2 * view_index));
  const Block& b = *block;
  const double x_max = b.width - 0.5, y_max = b.height - 0.5;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const double x = pixels[i].x(), y = pixels[i].y();
    scene::RaySample& s = out[i];
    if (!(x >= -0.5 && y >= -0.5 && x <= x_max && y <= y_max)) {
      s = scene::RaySample{};
      continue;
    }
    s.rgb = SourceRgb(b, impl_->options.interpolation, x, y);
    s.alpha = 1;
    s.depth = 0;
  }
}

std::optional<render::PinnedViewImage> LightField::PinViewImage(size_t view_index) const {
  RAYSPACE_CHECK(view_index < impl_->geometry.size(),
                 "view " << view_index << " of " << impl_->geometry.size());
  const BlockPtr block = impl_->cache.Acquire(static_cast<int>(2 * view_index));
  render::PinnedViewImage image;
  image.rgb = block->rgb.data();
  image.width = block->width;
  image.height = block->height;
  image.kernel = impl_->options.interpolation;
  if (impl_->options.minification == scene::Minification::kMip)
    image.pyramid = block->pyramid.get();
  image.hold = block;
  return image;
}

std::vector<LightField::ViewWeight> LightField::SelectViews(const glc::Ray& ray) const {
  Pinned pinned;
  std::vector<Impl::Candidate> chosen;
  std::vector<double> weights;
  impl_->Select(ray, pinned, chosen, weights);
  std::vector<ViewWeight> result;
  for (size_t i = 0; i < chosen.size(); ++i) {
    result.push_back({chosen[i].view, weights[i], chosen[i].angle, chosen[i].t, chosen[i].pixel});
  }
  return result;
}

void LightField::SetViews(int views) {
  RAYSPACE_CHECK(views >= 1, "views " << views);
  impl_->options.views = views;
  BeginRender();  // (the vertex table holds answers for the old k)
}

size_t LightField::ViewCount() const { return impl_->geometry.size(); }
const calib::Sequence& LightField::sequence() const { return impl_->sequence; }
const LightFieldOptions& LightField::options() const { return impl_->options; }

LightFieldStats LightField::Stats() const {
  const ImageCache::CacheStats cache = impl_->cache.Stats();
  return {cache.resident_bytes,
          cache.peak_resident_bytes,
          cache.loads,
          cache.hits,
          impl_->plane_fallbacks.load(),
          impl_->infinity_rays.load(),
          impl_->unseen_rays.load(),
          cache.filled_depth_pixels};
}

}  // namespace rayspace::lightfield

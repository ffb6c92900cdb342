// RaySpanSource: a radiance source that takes the tiler's ray path run by run.
//
// Within one mesh triangle the tiler's rays are affine (or, with sampling-plane
// weights, projective) in the output pixel, so a scanline run of samples is
// described by the triangle's map and the run's first sample. A source that
// exploits the coherence of a run (lightfield::LightField: views chosen once per
// run where that is provably what every ray of the run would choose) implements
// this next to RadianceSource::Sample; the tiler uses it when the source does.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "glc/ray.h"
#include "scene/radiance.h"

namespace rayspace::render {

// Rays i = 0 .. count - 1 of one run: q_i = (x + i * step, y, 1), ray_i =
// world_ray * q_i / (denominator . q_i) with the rows of world_ray the origin
// xyz and direction xyz (denominator = (0, 0, 1) without sampling weights: no
// division).
struct RaySpan {
  Eigen::Matrix<double, 6, 3> world_ray;
  Eigen::RowVector3d denominator = Eigen::RowVector3d(0, 0, 1);
  double x = 0, y = 0, step = 1;
  int count = 0;
  // The mesh triangle the run lies in, over which the same map gives the rays:
  // an id that names it within one SampleSpans call (-1: not given), and its
  // three vertices in output pixels (columns). A source may evaluate what it
  // needs at the vertices once per triangle and interpolate (lightfield::LightField).
  int triangle = -1;
  Eigen::Matrix<double, 2, 3> corners = Eigen::Matrix<double, 2, 3>::Zero();

  glc::Ray Ray(int i) const {
    const Eigen::Vector3d q(x + i * step, y, 1.0);
    Eigen::Matrix<double, 6, 1> value = world_ray * q;
    if (denominator != Eigen::RowVector3d(0, 0, 1)) value /= denominator.dot(q);
    return {value.head<3>(), value.tail<3>()};
  }
};

class RaySpanSource {
 public:
  virtual ~RaySpanSource() = default;
  // out: the samples of every span in order (sum of the counts). Each sample
  // equals RadianceSource::Sample of span.Ray(i); thread-safe.
  virtual void SampleSpans(std::span<const RaySpan> spans,
                           std::span<scene::RaySample> out) const = 0;
  // SampleSpans' answers as associated-alpha RGBA, written straight to the
  // caller's rows: span s's sample i at rgba[s][4 i .. 4 i + 3] = (alpha r,
  // alpha g, alpha b, alpha) of SampleSpans' answer, the same bits (float
  // products). The tiler's supersampling-1 path, which needs no depth and no
  // intermediate samples. Default: SampleSpans, then those products; a source
  // may write them directly (lightfield::LightField). Returns true if every
  // answer is opaque (alpha exactly 1: the caller has nothing to add behind
  // them). Thread-safe.
  virtual bool SampleSpansRgba(std::span<const RaySpan> spans, std::span<float* const> rgba) const {
    size_t total = 0;
    for (const RaySpan& span : spans) total += static_cast<size_t>(span.count);
    thread_local std::vector<scene::RaySample> answers;
    answers.resize(total);
    SampleSpans(spans, answers);
    const scene::RaySample* answer = answers.data();
    bool opaque = true;
    for (size_t s = 0; s < spans.size(); ++s) {
      for (int i = 0; i < spans[s].count; ++i, ++answer) {
        WriteRgba(*answer, rgba[s] + 4 * i);
        opaque = opaque && answer->alpha == 1.0f;
      }
    }
    return opaque;
  }
  // One answer as SampleSpansRgba writes it.
  static void WriteRgba(const scene::RaySample& answer, float* rgba) {
    rgba[0] = answer.alpha * answer.rgb.x();
    rgba[1] = answer.alpha * answer.rgb.y();
    rgba[2] = answer.alpha * answer.rgb.z();
    rgba[3] = answer.alpha;
  }
  // Called once before the SampleSpans calls of one render (RenderRows): a
  // source may drop what it kept from earlier calls for the ones to come (a
  // cache of answers, which must not depend on it). Thread-safe; default none.
  virtual void BeginRender() const {}
};

}  // namespace rayspace::render

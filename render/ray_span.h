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
  // Called once before the SampleSpans calls of one render (RenderRows): a
  // source may drop what it kept from earlier calls for the ones to come (a
  // cache of answers, which must not depend on it). Thread-safe; default none.
  virtual void BeginRender() const {}
};

}  // namespace rayspace::render

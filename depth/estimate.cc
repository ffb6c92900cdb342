#include "depth/estimate.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <tbb/parallel_for.h>

#include "base/error.h"
#include "depth/consistency.h"
#include "depth/fill.h"
#include "depth/median.h"
#include "depth/plane_sweep.h"
#include "depth/stereo_view.h"
#include "io/progress.h"

namespace rayspace::depth {
namespace {

// The coarse pass only has to find where the scene is: a looser agreement than
// the final check (its hypothesis steps are coarser).
constexpr double kCoarseConsistency = 0.05;
constexpr int kCoarseWindow = 5;
// Coarse depths whose matching cost is above this (ZNCC below 0.5) do not count
// as scene points: textureless or ambiguous windows that aggregation filled in.
constexpr float kCoarseMaxCost = 0.25f;
// Share of the coarse points left out at either end of the depth range (the
// coarse sweep's own outliers).
constexpr double kRangeQuantile = 0.02;
// The range found is widened by this share of its span on either side: the
// coarse sweep sees less of small tall structures (roofs near the image border)
// than the full-resolution sweep does.
constexpr double kRangeMargin = 0.25;

std::string Text(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string ViewName(const calib::Sequence& sequence, std::string_view where, size_t i) {
  return std::string(where) + ": views[" + std::to_string(i) + "] (id \"" + sequence.views[i].id +
         "\")";
}

// World points of the known pixels of `depth` (a pinhole camera's map).
std::vector<Eigen::Vector3d> PointsOf(const cv::Mat& depth, const calib::Camera& camera) {
  const Eigen::Matrix3d k_inv = PinholeMatrix(camera).inverse();
  std::vector<Eigen::Vector3d> points;
  for (int y = 0; y < depth.rows; ++y) {
    const float* z = depth.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      if (z[x] > 0)
        points.push_back(camera.world_from_cam * (z[x] * (k_inv * Eigen::Vector3d(x, y, 1))));
    }
  }
  return points;
}

double Coverage(const cv::Mat& depth) {
  return depth.empty() ? 0.0 : static_cast<double>(cv::countNonZero(depth > 0)) / depth.total();
}

}  // namespace

double MatchingSigma(double smoothing, int width) {
  return smoothing * std::min(1.0, width / kSmoothingWidth);
}

void CheckDepthOptions(const DepthOptions& o) {
  if (o.neighbours < 1 || o.neighbours > 16) {
    throw InputError("--neighbours: expected 1 to 16 views, got " + std::to_string(o.neighbours));
  }
  if (o.window < 3 || o.window > 31 || o.window % 2 == 0) {
    throw InputError("--window: expected an odd size from 3 to 31 px, got " +
                     std::to_string(o.window));
  }
  if (o.hypotheses < 8 || o.hypotheses > 1024) {
    throw InputError("--hypotheses: expected 8 to 1024 planes, got " +
                     std::to_string(o.hypotheses));
  }
  if (!(o.scale > 0 && o.scale <= 1)) {
    throw InputError("--scale: expected a fraction of the image size in (0, 1], got " +
                     Text(o.scale));
  }
  if (!(o.consistency > 0 && o.consistency < 1)) {
    throw InputError("--consistency: expected a relative depth agreement in (0, 1), got " +
                     Text(o.consistency));
  }
  if (!(o.smoothing >= 0 && o.smoothing <= 8)) {
    throw InputError("smoothing: expected a low-pass sigma from 0 to 8 px, got " +
                     Text(o.smoothing));
  }
  if (o.depth_range) CheckUserDepthRange(o.depth_range->first, o.depth_range->second);
}

DepthEstimate EstimateDepth(const calib::Sequence& sequence, const DepthOptions& options,
                            std::string_view where, ViewRange range_of_views) {
  CheckDepthOptions(options);
  const int n = static_cast<int>(sequence.views.size());
  if (n < 2) {
    throw InputError(std::string(where) +
                     ": views: depth from images needs at least 2 views, got " + std::to_string(n));
  }
  std::optional<DepthRange> user_range;
  if (options.depth_range) {
    user_range = CheckUserDepthRange(options.depth_range->first, options.depth_range->second);
  }
  std::vector<calib::Camera> cameras;
  for (const calib::View& view : sequence.views) cameras.push_back(view.camera);

  // --- 1. Candidates and frustum ranges (cameras only: errors before any image).
  std::vector<std::vector<int>> candidates(n);
  std::vector<DepthRange> frustum(n);
  tbb::parallel_for(0, n, [&](int i) {
    candidates[i] = CandidateNeighbours(cameras, i, options.neighbours);
    DepthRange range{std::numeric_limits<double>::infinity(), 0};
    for (int j : candidates[i]) {
      const std::optional<DepthRange> shared = SharedFrustum(cameras[i], cameras[j]);
      range.near = std::min(range.near, shared->near);
      range.far = std::max(range.far, shared->far);
    }
    frustum[i] = range;
  });
  for (int i = 0; i < n; ++i) {
    if (candidates[i].empty()) {
      throw InputError(ViewName(sequence, where, i) +
                       ": shares no field of view with any other view (no view with a baseline "
                       "sees a quarter of its image at any depth)");
    }
    if (user_range) frustum[i] = *user_range;
  }

  // Views [begin, end) get maps; the others are computed only where those need
  // them (the neighbours' sweeps for the consistency check, and what those sweeps
  // need in turn), each by the same code as in a whole run.
  const int begin = range_of_views.begin, end = range_of_views.end < 0 ? n : range_of_views.end;
  RAYSPACE_CHECK(0 <= begin && begin < end && end <= n,
                 "views [" << begin << ", " << end << ") of " << n);
  std::vector<int> wanted;
  for (int i = begin; i < end; ++i) wanted.push_back(i);
  io::Progress progress("depth", 4 * static_cast<int64_t>(wanted.size()), options.quiet);
  const auto advance = [&](int i) {
    if (i >= begin && i < end) progress.Advance();
  };
  // The views of `views` not yet `done`, each once, in index order (marked done).
  const auto missing = [n](const std::vector<int>& views, std::vector<char>& done) {
    std::vector<char> take(n, 0);
    for (int i : views) take[i] = !done[i];
    std::vector<int> result;
    for (int i = 0; i < n; ++i) {
      if (take[i]) {
        result.push_back(i);
        done[i] = 1;
      }
    }
    return result;
  };
  // `views` and the views each of them names in `lists`.
  const auto with = [](const std::vector<int>& views, const std::vector<std::vector<int>>& lists) {
    std::vector<int> result = views;
    for (int i : views) result.insert(result.end(), lists[i].begin(), lists[i].end());
    return result;
  };

  // --- Images: coarse and sweep resolution.
  std::vector<StereoView> fine(n), coarse(n);
  std::vector<calib::Camera> coarse_cameras(n), fine_cameras(n);
  std::vector<char> prepared(n, 0);
  const auto prepare = [&](const std::vector<int>& views) {
    const std::vector<int> todo = missing(views, prepared);
    tbb::parallel_for(0, static_cast<int>(todo.size()), [&](int t) {
      const int i = todo[t];
      const calib::Camera& camera = cameras[i];
      const double coarse_factor = std::min(
          options.scale, static_cast<double>(kCoarseSide) / std::max(camera.width, camera.height));
      std::vector<StereoView> views =
          PrepareStereoViews(sequence.views[i], {options.scale, coarse_factor},
                             MatchingSigma(options.smoothing, camera.width));
      fine[i] = std::move(views[0]);
      coarse[i] = std::move(views[1]);
      coarse_cameras[i] = coarse[i].camera;
      fine_cameras[i] = fine[i].camera;
      advance(i);
    });
  };

  // --- 2. Coarse sweep over the frustum range.
  SweepOptions coarse_options;
  coarse_options.window = std::min(options.window, kCoarseWindow);
  coarse_options.hypotheses = 2 * options.hypotheses;
  std::vector<cv::Mat> coarse_depth(n);
  std::vector<char> coarse_swept(n, 0);
  const auto coarse_sweep = [&](const std::vector<int>& views) {
    prepare(with(views, candidates));
    for (int i : missing(views, coarse_swept)) {
      std::vector<const StereoView*> neighbour_views;
      for (int j : candidates[i]) neighbour_views.push_back(&coarse[j]);
      const SweepResult sweep = PlaneSweep(coarse[i], neighbour_views, frustum[i], coarse_options);
      coarse_depth[i] = sweep.depth.clone();
      coarse_depth[i].setTo(0, sweep.cost > kCoarseMaxCost);
      advance(i);
    }
  };
  // --- 3. Final neighbours and ranges from the coarse scene points.
  DepthEstimate estimate;
  estimate.views.resize(n);
  std::vector<std::vector<int>> neighbours(n);
  std::vector<char> selected(n, 0);
  const auto select = [&](const std::vector<int>& views) {
    coarse_sweep(with(views, candidates));
    const std::vector<int> todo = missing(views, selected);
    tbb::parallel_for(0, static_cast<int>(todo.size()), [&](int t) {
      const int i = todo[t];
      const ConsistentDepth checked = CheckConsistency(
          i, coarse_cameras, coarse_depth, candidates[i],
          {kCoarseConsistency, std::min<int>(2, static_cast<int>(candidates[i].size()))});
      const std::vector<Eigen::Vector3d> points = PointsOf(checked.depth, coarse_cameras[i]);
      ViewDepth& view = estimate.views[i];
      view.neighbours = SelectNeighbours(cameras, i, points, options.neighbours);
      if (view.neighbours.empty()) {
        // Nothing matched at the coarse level: keep the candidates.
        for (int j : candidates[i]) view.neighbours.push_back({j, 0, 0, 0});
      }
      for (const Neighbour& neighbour : view.neighbours) neighbours[i].push_back(neighbour.view);
      if (user_range) {
        view.range = *user_range;
        view.range_source = "user";
      } else if (const std::optional<DepthRange> range =
                     RangeFromPoints(coarse_cameras[i], sequence.sparse_points, frustum[i],
                                     kRangeQuantile, kRangeMargin)) {
        view.range = *range;
        view.range_source = "sparse points";
      } else if (const std::optional<DepthRange> range = RangeFromPoints(
                     coarse_cameras[i], points, frustum[i], kRangeQuantile, kRangeMargin)) {
        view.range = *range;
        view.range_source = "coarse sweep";
      } else {
        view.range = frustum[i];
        view.range_source = "frustum";
      }
    });
  };

  // --- 4. The sweep at the working resolution.
  SweepOptions sweep_options;
  sweep_options.window = options.window;
  sweep_options.hypotheses = options.hypotheses;
  std::vector<cv::Mat> raw(n);
  std::vector<char> swept(n, 0);
  select(wanted);
  const std::vector<int> to_sweep = with(wanted, neighbours);
  select(to_sweep);
  prepare(with(to_sweep, neighbours));
  for (int i : missing(to_sweep, swept)) {
    std::vector<const StereoView*> views;
    for (int j : neighbours[i]) views.push_back(&fine[j]);
    raw[i] = PlaneSweep(fine[i], views, estimate.views[i].range, sweep_options).depth;
    advance(i);
  }

  // --- 5. Consistency, then the view's own pixels.
  tbb::parallel_for(begin, end, [&](int i) {
    const ConsistentDepth checked = MedianFilterDepth(FillSmallHoles(
        CheckConsistency(i, fine_cameras, raw, neighbours[i], {options.consistency, 1}), raw[i],
        fine[i].grey));
    ViewDepth& view = estimate.views[i];
    view.depth = ToViewPixels(checked.depth, fine[i], cameras[i], /*is_depth=*/true);
    view.confidence = ToViewPixels(checked.confidence, fine[i], cameras[i], /*is_depth=*/false);
    view.confidence.setTo(0, view.depth <= 0);
    view.coverage = Coverage(view.depth);
    advance(i);
  });
  return estimate;
}

nlohmann::json DepthEstimate::Report(const calib::Sequence& sequence) const {
  nlohmann::json views_json = nlohmann::json::array();
  for (size_t i = 0; i < views.size(); ++i) {
    const ViewDepth& view = views[i];
    nlohmann::json neighbours_json = nlohmann::json::array();
    for (const Neighbour& neighbour : view.neighbours) {
      neighbours_json.push_back({{"id", sequence.views[neighbour.view].id},
                                 {"overlap", neighbour.overlap},
                                 {"angle_deg", neighbour.angle_deg}});
    }
    nlohmann::json range = {{"near", view.range.near}, {"source", view.range_source}};
    range["far"] =
        std::isfinite(view.range.far) ? nlohmann::json(view.range.far) : nlohmann::json("infinity");
    const double mean_confidence =
        view.coverage > 0 ? cv::mean(view.confidence, view.depth > 0)[0] : 0.0;
    views_json.push_back({{"id", sequence.views[i].id},
                          {"neighbours", neighbours_json},
                          {"depth_range", range},
                          {"coverage", view.coverage},
                          {"mean_confidence", mean_confidence}});
  }
  return {{"views", views_json}};
}

}  // namespace rayspace::depth

#include "apps/layout_generators.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>

#include "base/error.h"
#include "calib/camera.h"
#include "calib/dominant_plane.h"
#include "glc/plane.h"
#include "io/image_io.h"
#include "mosaic/fragment.h"
#include "mosaic/ray_mesh.h"
#include "mosaic/tiling_check.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;
using RayAt = std::function<std::optional<glc::Ray>(const Eigen::Vector2d&)>;

// The ground geometry shared by the generators (see the header).
struct Ground {
  std::string where;  // the sequence file, for errors
  calib::Sequence sequence;
  calib::PlaneEstimate estimate;
  std::vector<Eigen::Vector3d> points;  // g_i: principal ray on the plane
  std::vector<double> track;            // cumulative ground distance
  Eigen::Vector3d origin, ea, eb;       // output axes on the plane
  double res = 1;                       // metres per output pixel

  Eigen::Vector2d ToOutput(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - origin;
    return {d.dot(ea) / res, d.dot(eb) / res};
  }
  std::optional<Eigen::Vector2d> RayToOutput(const glc::Ray& ray) const {
    const double t = glc::PlaneRayParameter(estimate.plane, ray.origin, ray.direction);
    if (!(t > 0)) return std::nullopt;
    return ToOutput(ray.origin + t * ray.direction);
  }
};

Eigen::Vector2d PrincipalPixel(const calib::Camera& camera) {
  return {camera.intrinsics.cx, camera.intrinsics.cy};
}

Ground MakeGround(const fs::path& file) {
  Ground ground;
  ground.where = file.string();
  ground.sequence = calib::LoadSequence(file);
  const calib::Sequence& sequence = ground.sequence;
  const std::string& where = ground.where;
  if (sequence.views.size() < 2) {
    throw InputError(where + ": views: a panorama needs at least 2 views, the sequence has " +
                     std::to_string(sequence.views.size()));
  }
  Eigen::Vector3d mean_axis = Eigen::Vector3d::Zero();
  for (const calib::View& view : sequence.views) mean_axis += calib::OpticalAxis(view.camera);
  if (sequence.kind == calib::SequenceKind::kTurntable ||
      mean_axis.norm() < 0.5 * static_cast<double>(sequence.views.size())) {
    throw InputError(where +
                     ": the views look from all around (a turntable): a panorama needs a flight "
                     "whose views look the same way (for a turntable use `rayspace layout omni` "
                     "or `neocubist`)");
  }
  ground.estimate = calib::EstimateDominantPlane(sequence);
  const glc::Plane& plane = ground.estimate.plane;
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    const calib::Camera& camera = sequence.views[i].camera;
    const glc::Ray ray = calib::PixelToRay(camera, PrincipalPixel(camera));
    const double t = glc::PlaneRayParameter(plane, ray.origin, ray.direction);
    const double cosine = std::abs(ray.direction.normalized().dot(plane.normal));
    if (!(t > 0) || cosine < std::sin(15 * 3.14159265358979323846 / 180)) {
      throw InputError(where + ": views[" + std::to_string(i) + "] (\"" + sequence.views[i].id +
                       "\"): its optical axis does not meet the dominant plane at more than 15 "
                       "degrees in front of it (" +
                       ground.estimate.note + ")");
    }
    ground.points.push_back(ray.origin + t * ray.direction);
    ground.track.push_back(
        i == 0 ? 0.0 : ground.track.back() + (ground.points[i] - ground.points[i - 1]).norm());
  }
  const Eigen::Vector3d travel = ground.points.back() - ground.points.front();
  const Eigen::Vector3d along = travel - travel.dot(plane.normal) * plane.normal;
  const calib::Camera& first = sequence.views.front().camera;
  const double first_distance =
      (ground.points.front() - calib::CameraCenter(first)).dot(calib::OpticalAxis(first));
  if (!(along.norm() > 1e-3 * first_distance)) {
    throw InputError(where +
                     ": the views do not move along the dominant plane (first and last "
                     "look at the same place): a panorama needs a flight");
  }
  ground.ea = along.normalized();
  ground.eb = plane.normal.cross(ground.ea);
  // Not mirrored: the first view's image axes keep their orientation in the output.
  const Eigen::Matrix3d rotation = first.world_from_cam.linear();
  const Eigen::Vector3d cx = rotation.col(0), cy = rotation.col(1);
  if (cx.dot(ground.ea) * cy.dot(ground.eb) - cy.dot(ground.ea) * cx.dot(ground.eb) < 0) {
    ground.eb = -ground.eb;
  }
  ground.origin = ground.points.front();
  ground.res = first_distance / first.intrinsics.fx;
  return ground;
}

// Affine map (output from fragment pixels) fitted by least squares to the rays
// of a 5x5 grid over [x0, x1] x [y0, y1] on the plane.
Eigen::Affine2d FitPlacement(const Ground& ground, const RayAt& ray_at, const Eigen::Vector2d& lo,
                             const Eigen::Vector2d& hi, const std::string& what) {
  Eigen::MatrixXd a(25, 3);
  Eigen::MatrixXd b(25, 2);
  int rows = 0;
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 5; ++i) {
      const Eigen::Vector2d p(lo.x() + (hi.x() - lo.x()) * i / 4.0,
                              lo.y() + (hi.y() - lo.y()) * j / 4.0);
      const auto ray = ray_at(p);
      if (!ray) continue;
      const auto q = ground.RayToOutput(*ray);
      if (!q) continue;
      a.row(rows) << p.x(), p.y(), 1.0;
      b.row(rows) = q->transpose();
      ++rows;
    }
  }
  if (rows < 6) {
    throw InputError(ground.where + ": " + what + ": its rays do not meet the dominant plane");
  }
  const Eigen::MatrixXd m = a.topRows(rows).colPivHouseholderQr().solve(b.topRows(rows));
  Eigen::Affine2d placement = Eigen::Affine2d::Identity();
  placement.matrix().topRows<2>() = m.transpose();
  // Whole pixels where the map is a copy (a signed permutation, integer shift).
  Eigen::Matrix2d snapped = placement.linear().array().round().matrix();
  const bool permutation =
      std::abs(std::abs(snapped.determinant()) - 1) < 1e-12 && snapped.cwiseAbs().sum() == 2;
  if (permutation && (placement.linear() - snapped).cwiseAbs().maxCoeff() < 1e-5) {
    placement.linear() = snapped;
    // Half-pixel offsets (a principal point at (w-1)/2 of an even width) round
    // the same way for every fragment, whatever their rounding noise.
    placement.translation() = (placement.translation().array() + 0.5 + 1e-4).floor().matrix();
  }
  return placement;
}

// The convex polygon clipped to a.p + c >= 0.
std::vector<Eigen::Vector2d> Clip(const std::vector<Eigen::Vector2d>& polygon,
                                  const Eigen::Vector2d& a, double c) {
  std::vector<Eigen::Vector2d> out;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d& p = polygon[i];
    const Eigen::Vector2d& q = polygon[(i + 1) % polygon.size()];
    const double fp = a.dot(p) + c, fq = a.dot(q) + c;
    if (fp >= 0) out.push_back(p);
    if ((fp >= 0) != (fq >= 0)) out.push_back(p + fp / (fp - fq) * (q - p));
  }
  // No repeated corners (a cut through a corner): the crop must not touch itself.
  std::vector<Eigen::Vector2d> unique;
  for (const auto& p : out) {
    if (unique.empty() || (p - unique.back()).norm() > 1e-9) unique.push_back(p);
  }
  while (unique.size() > 1 && (unique.front() - unique.back()).norm() <= 1e-9) unique.pop_back();
  return unique;
}

// The fragment rectangle cut to the output band x0 <= x <= x1 (via the placement).
std::vector<Eigen::Vector2d> BandCrop(int width, int height, const Eigen::Affine2d& placement,
                                      double x0, double x1) {
  const double w = width - 0.5, h = height - 0.5;
  std::vector<Eigen::Vector2d> polygon = {{-0.5, -0.5}, {w, -0.5}, {w, h}, {-0.5, h}};
  const Eigen::Vector2d row = placement.linear().row(0).transpose();
  const double t = placement.translation().x();
  if (std::isfinite(x0)) polygon = Clip(polygon, row, t - x0);
  if (std::isfinite(x1)) polygon = Clip(polygon, -row, x1 - t);
  return polygon;
}

// World ray of a resolved strip fragment (pushbroom / cross-slit): the affine
// combination of its generators' world rays, exact for both formulas.
RayAt StripRays(const mosaic::Fragment& fragment) {
  Eigen::Matrix3d pixels;
  for (int i = 0; i < 3; ++i) pixels.col(i) << fragment.generators[i].pixel, 1.0;
  const Eigen::Matrix3d inverse = pixels.inverse();
  return [fragment, inverse](const Eigen::Vector2d& p) -> std::optional<glc::Ray> {
    const Eigen::Vector3d bary = inverse * Eigen::Vector3d(p.x(), p.y(), 1);
    glc::Ray ray;
    ray.origin.setZero();
    ray.direction.setZero();
    for (int i = 0; i < 3; ++i) {
      ray.origin += bary(i) * fragment.generators[i].origin;
      ray.direction += bary(i) * fragment.generators[i].direction;
    }
    return ray;
  };
}

RayAt ViewRays(const calib::Camera& camera) {
  return [camera](const Eigen::Vector2d& p) { return calib::TryPixelToRay(camera, p); };
}

nlohmann::json PlaneJson(const calib::PlaneEstimate& estimate) {
  const glc::Plane& p = estimate.plane;
  return {{"point", {p.point.x(), p.point.y(), p.point.z()}},
          {"normal", {p.normal.x(), p.normal.y(), p.normal.z()}},
          {"source", estimate.source},
          {"note", estimate.note}};
}

// A placed fragment before the output extent is known.
struct Placed {
  mosaic::FragmentSpec spec;
  RayAt rays;
};

// Output size and integer shift from the placed crops: x over their union, y over
// the part every key region covers (`keys` = the first entries of `placed`).
void FinishLayout(std::vector<Placed>& placed, size_t keys, mosaic::Layout* layout) {
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
  double y_lo = -std::numeric_limits<double>::infinity(), y_hi = -y_lo;
  for (size_t i = 0; i < placed.size(); ++i) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& p : placed[i].spec.crop) {
      const Eigen::Vector2d q = placed[i].spec.output_from_fragment * p;
      x_min = std::min(x_min, q.x());
      x_max = std::max(x_max, q.x());
      lo = std::min(lo, q.y());
      hi = std::max(hi, q.y());
    }
    if (i < keys) {
      // The crop's extent along y at its band is approximated by its corners: a
      // rectangle cut by vertical lines for views parallel to the plane.
      y_lo = std::max(y_lo, lo);
      y_hi = std::min(y_hi, hi);
    }
  }
  const double sx = std::ceil(x_min + 0.5), sy = std::ceil(y_lo + 0.5);
  layout->width = static_cast<int>(std::floor(x_max + 0.5 - sx));
  layout->height = static_cast<int>(std::floor(y_hi + 0.5 - sy));
  for (Placed& p : placed) {
    p.spec.output_from_fragment.pretranslate(Eigen::Vector2d(-sx, -sy));
    layout->fragments.push_back(p.spec);
  }
}

mosaic::Layout BaseLayout(const fs::path& sequence_file, const Ground& ground, int cell_px,
                          int views_per_ray) {
  mosaic::Layout layout;
  layout.where = "generated layout";
  layout.sequence = fs::absolute(sequence_file).lexically_normal();
  layout.cell_px = cell_px;
  layout.radiance.proxy = mosaic::ProxyChoice::kAuto;
  layout.radiance.plane = ground.estimate.plane;
  layout.radiance.views = views_per_ray;
  return layout;
}

// The ground resolution (metres per output pixel) at which the shared band is at
// least `target` rows high, starting from `res`: one proportional step, then small
// steps down while the rounding of the band's edges still loses a row.
double ResolutionForHeight(double res, int target, const std::function<int(double)>& height_at) {
  const int first = height_at(res);
  if (first < 1) return res;  // no band: the caller's check reports it
  res *= static_cast<double>(first) / target;
  for (int step = 0; step < 64 && height_at(res) < target; ++step) res *= 1 - 0.25 / target;
  return res;
}

void CheckCommon(int height, double ground_resolution, int cell_px, int views_per_ray) {
  if (height < 0) throw InputError("--height: must be >= 1 (or 0 = from the resolution)");
  if (!(std::isfinite(ground_resolution) && ground_resolution >= 0)) {
    throw InputError("--ground-resolution: must be > 0 metres per pixel (or 0 = the views')");
  }
  if (height > 0 && ground_resolution > 0) {
    throw InputError("--height and --ground-resolution: give at most one");
  }
  if (cell_px < 1) throw InputError("--cell: must be at least 1");
  if (views_per_ray < 1) throw InputError("--views-per-ray: must be at least 1");
}

mosaic::FragmentSpec StripSpec(const std::string& name, Transition kind, const calib::View& from,
                               const calib::View& to, int width, int height,
                               double ground_distance) {
  mosaic::FragmentSpec spec;
  spec.name = name;
  spec.kind =
      kind == Transition::kXslit ? mosaic::FragmentKind::kXslit : mosaic::FragmentKind::kPushbroom;
  spec.from_view = from.id;
  spec.to_view = to.id;
  spec.width = width;
  spec.height = height;
  spec.second_slit_distance = 2 * ground_distance;
  return spec;
}

// Resolves a strip spec (generators) against the sequence.
mosaic::Fragment ResolveStrip(const mosaic::FragmentSpec& spec, const calib::Sequence& sequence,
                              const fs::path& sequence_file) {
  mosaic::Layout one;
  one.where = sequence_file.string();
  one.sequence = sequence_file;
  one.fragments = {spec};
  return mosaic::ResolveFragment(one, 0, sequence);
}

}  // namespace

Transition ParseTransition(const std::string& name, const std::string& where) {
  if (name == "blend") return Transition::kBlend;
  if (name == "pushbroom") return Transition::kPushbroom;
  if (name == "xslit") return Transition::kXslit;
  throw InputError(where + ": unknown transition \"" + name +
                   "\" (expected blend, pushbroom or xslit)");
}

GeneratedLayout MakePanoramaLayout(const fs::path& sequence_file, const PanoramaOptions& options) {
  CheckCommon(options.height, options.ground_resolution, options.cell_px, options.views_per_ray);
  if (!(std::isfinite(options.every_m) && options.every_m >= 0)) {
    throw InputError("--every-m: must be > 0 metres (or 0 = automatic)");
  }
  if (options.every_views < 0) throw InputError("--every: must be >= 1 views (or 0 = automatic)");
  if (options.every_m > 0 && options.every_views > 0) {
    throw InputError("--every-m and --every: give at most one");
  }
  if (!(options.transition_fraction > 0 && options.transition_fraction < 1)) {
    throw InputError("--transition-width: must be in (0, 1)");
  }
  Ground ground = MakeGround(sequence_file);
  const calib::Sequence& sequence = ground.sequence;
  const int n = static_cast<int>(sequence.views.size());

  // --- Key views.
  std::vector<int> keys = {0};
  if (options.every_views > 0) {
    for (int i = options.every_views; i < n; i += options.every_views) keys.push_back(i);
  } else if (options.every_m > 0) {
    for (double s = options.every_m; s < ground.track.back() + 0.5 * options.every_m;
         s += options.every_m) {
      int best = keys.back();
      for (int i = keys.back(); i < n; ++i) {
        if (std::abs(ground.track[i] - s) < std::abs(ground.track[best] - s)) best = i;
      }
      if (best != keys.back()) keys.push_back(best);
    }
  } else {
    // The longest step (in views) from the first view that keeps the ground
    // point within 45% of the image from the centre; keys evenly spaced by it.
    const calib::Camera& camera = sequence.views.front().camera;
    int step = 1;
    for (int i = 1; i < n; ++i) {
      const auto p = calib::ProjectToPixel(camera, ground.points[i]);
      if (!p) break;
      const Eigen::Vector2d offset = (*p - PrincipalPixel(camera)).cwiseAbs();
      if (offset.x() > 0.45 * camera.width || offset.y() > 0.45 * camera.height) break;
      step = i;
    }
    const int segments = (n - 1 + step - 1) / step;
    for (int j = 1; j <= segments; ++j) {
      keys.push_back(static_cast<int>(std::lround(static_cast<double>(j) * (n - 1) / segments)));
    }
  }
  if (keys.back() != n - 1 && options.every_views > 0) keys.push_back(n - 1);
  if (keys.size() < 2) {
    throw InputError(ground.where + ": only one key view (--every-m " +
                     std::to_string(options.every_m) + " is longer than the ground track, " +
                     std::to_string(ground.track.back()) + " m)");
  }
  // Neighbouring keys must see each other's ground points.
  for (size_t j = 0; j + 1 < keys.size(); ++j) {
    const calib::View& a = sequence.views[keys[j]];
    const calib::View& b = sequence.views[keys[j + 1]];
    if (!calib::WorldToPixel(a.camera, ground.points[keys[j + 1]]) ||
        !calib::WorldToPixel(b.camera, ground.points[keys[j]])) {
      throw InputError(ground.where + ": views \"" + a.id + "\" and \"" + b.id +
                       "\" do not overlap (neither sees the other's centre on the dominant "
                       "plane): the panorama would have a hole; use closer key views (--every)");
    }
  }

  auto build = [&](double res) {
    ground.res = res;
    std::vector<Eigen::Affine2d> placement;
    std::vector<double> centre_x;
    for (int key : keys) {
      const calib::Camera& camera = sequence.views[key].camera;
      const Eigen::Vector2d lo(0, 0), hi(camera.width - 1, camera.height - 1);
      placement.push_back(FitPlacement(ground, ViewRays(camera), lo, hi,
                                       "view \"" + sequence.views[key].id + "\""));
      centre_x.push_back((placement.back() * PrincipalPixel(camera)).x());
    }
    for (size_t j = 0; j + 1 < keys.size(); ++j) {
      if (!(centre_x[j + 1] > centre_x[j] + 1)) {
        throw InputError(ground.where + ": views \"" + sequence.views[keys[j]].id + "\" and \"" +
                         sequence.views[keys[j + 1]].id +
                         "\": the ground track turns back or stands still between them");
      }
    }
    const double inf = std::numeric_limits<double>::infinity();
    const double f = options.transition_fraction;
    const bool strips = options.transition != Transition::kBlend;
    const double seam_fraction = 0.1;  // of the key spacing: strips and keys overlap there
    std::vector<Placed> placed;
    nlohmann::json key_json = nlohmann::json::array();
    for (size_t j = 0; j < keys.size(); ++j) {
      const calib::View& view = sequence.views[keys[j]];
      const double gap_left = j > 0 ? centre_x[j] - centre_x[j - 1] : 0;
      const double gap_right = j + 1 < keys.size() ? centre_x[j + 1] - centre_x[j] : 0;
      double x0 = -inf, x1 = inf;
      if (strips) {
        if (j > 0) x0 = centre_x[j] - (1 - f) * gap_left / 2 - seam_fraction * gap_left;
        if (j + 1 < keys.size())
          x1 = centre_x[j] + (1 - f) * gap_right / 2 + seam_fraction * gap_right;
      } else {
        if (j > 0) x0 = centre_x[j] - gap_left / 2 - f * gap_left / 2;
        if (j + 1 < keys.size()) x1 = centre_x[j] + gap_right / 2 + f * gap_right / 2;
      }
      Placed p;
      p.spec.name = "key" + std::to_string(j);
      p.spec.kind = mosaic::FragmentKind::kView;
      p.spec.view = view.id;
      p.spec.output_from_fragment = placement[j];
      p.spec.crop = BandCrop(view.camera.width, view.camera.height, placement[j], x0, x1);
      p.rays = ViewRays(view.camera);
      placed.push_back(p);
      key_json.push_back({{"view", view.id}, {"track_m", ground.track[keys[j]]}});
    }
    if (strips) {
      for (size_t j = 0; j + 1 < keys.size(); ++j) {
        const calib::View& from = sequence.views[keys[j]];
        const calib::View& to = sequence.views[keys[j + 1]];
        const double gap = centre_x[j + 1] - centre_x[j];
        const double distance = (ground.points[keys[j]] - calib::CameraCenter(from.camera)).norm();
        const int width = std::max(2, static_cast<int>(std::lround(gap)) + 1);
        // The strip spans the key views' extent across the track: the view axis
        // that the key's placement turns into output y.
        const Eigen::Matrix2d linear = placement[j].linear();
        const bool across_is_x = std::abs(linear(1, 0)) > std::abs(linear(1, 1));
        const int view_rows = across_is_x ? from.camera.width : from.camera.height;
        // The strip's middle row looks along the view's optical axis, which meets
        // the image at the principal point, not necessarily at its middle: rows
        // beyond the view's at either end (at least one, more for an off-centre
        // principal point) so that, placed on the ground, the strip reaches the
        // keys' first and last rows (else the output's last cell row under the
        // strip is a hole).
        const double principal =
            across_is_x ? from.camera.intrinsics.cx : from.camera.intrinsics.cy;
        const int margin =
            1 + static_cast<int>(std::ceil(std::abs(principal - (view_rows - 1) / 2.0)));
        const int across = view_rows + 2 * margin;
        mosaic::FragmentSpec spec = StripSpec(
            std::string(options.transition == Transition::kXslit ? "xslit" : "pushbroom") +
                std::to_string(j),
            options.transition, from, to, width, across, distance);
        const mosaic::Fragment fragment = ResolveStrip(spec, sequence, sequence_file);
        const RayAt rays = StripRays(fragment);
        spec.output_from_fragment = FitPlacement(ground, rays, Eigen::Vector2d(0, 0),
                                                 Eigen::Vector2d(width - 1, across - 1), spec.name);
        spec.crop = BandCrop(width, across, spec.output_from_fragment,
                             centre_x[j] + (1 - f) * gap / 2 - seam_fraction * gap,
                             centre_x[j + 1] - (1 - f) * gap / 2 + seam_fraction * gap);
        placed.push_back({spec, rays});
      }
    }
    mosaic::Layout layout =
        BaseLayout(sequence_file, ground, options.cell_px, options.views_per_ray);
    FinishLayout(placed, keys.size(), &layout);
    if (layout.width < 1 || layout.height < 1) {
      throw InputError(ground.where + ": the key views share no band across the track (output " +
                       std::to_string(layout.width) + " x " + std::to_string(layout.height) + ")");
    }
    return std::pair{layout, key_json};
  };

  double res = ground.res;
  if (options.ground_resolution > 0) res = options.ground_resolution;
  auto [layout, key_json] = build(res);
  if (options.height > 0) {
    res = ResolutionForHeight(res, options.height, [&](double r) { return build(r).first.height; });
    std::tie(layout, key_json) = build(res);
    layout.height = std::min(layout.height, options.height);  // crop the band to the target
  }
  mosaic::ValidateLayout(layout);

  GeneratedLayout result;
  result.layout = layout;
  result.summary = {{"kind", "panorama"},
                    {"sequence", layout.sequence.string()},
                    {"views", n},
                    {"plane", PlaneJson(ground.estimate)},
                    {"ground_resolution_m", res},
                    {"track_m", ground.track.back()},
                    {"keys", key_json},
                    {"transition", options.transition == Transition::kBlend       ? "blend"
                                   : options.transition == Transition::kPushbroom ? "pushbroom"
                                                                                  : "xslit"},
                    {"fragments", layout.fragments.size()},
                    {"output", {{"width", layout.width}, {"height", layout.height}}}};
  return result;
}

GeneratedLayout MakeStripLayout(const fs::path& sequence_file, const StripOptions& options) {
  CheckCommon(options.height, options.ground_resolution, options.cell_px, options.views_per_ray);
  if (options.kind == Transition::kBlend) throw InputError("--kind: expected pushbroom or xslit");
  Ground ground = MakeGround(sequence_file);
  const calib::Sequence& sequence = ground.sequence;
  const calib::View& from = sequence.views.front();
  const calib::View& to = sequence.views.back();
  const Eigen::Vector3d c0 = calib::CameraCenter(from.camera), c1 = calib::CameraCenter(to.camera);
  const double length = (c1 - c0).norm();
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    const Eigen::Vector3d c = calib::CameraCenter(sequence.views[i].camera);
    const double s =
        std::clamp((c - c0).dot(c1 - c0) / std::max(length * length, 1e-300), 0.0, 1.0);
    if ((c - (c0 + s * (c1 - c0))).norm() > 0.02 * length) {
      throw InputError(ground.where + ": views[" + std::to_string(i) + "] (\"" +
                       sequence.views[i].id +
                       "\") lies off the straight line from the first to the last view: a strip "
                       "needs a straight path (use `rayspace layout panorama`)");
    }
  }
  auto build = [&](double res) {
    ground.res = res;
    const double gap = ((ground.points.back() - ground.points.front()).dot(ground.ea)) / res;
    const int width = std::max(2, static_cast<int>(std::lround(gap)) + 1);
    const double distance = (ground.points.front() - c0).norm();
    mosaic::FragmentSpec spec =
        StripSpec(options.kind == Transition::kXslit ? "xslit" : "pushbroom", options.kind, from,
                  to, width, from.camera.height, distance);
    const mosaic::Fragment fragment = ResolveStrip(spec, sequence, sequence_file);
    const RayAt rays = StripRays(fragment);
    spec.output_from_fragment =
        FitPlacement(ground, rays, Eigen::Vector2d(0, 0),
                     Eigen::Vector2d(width - 1, from.camera.height - 1), spec.name);
    spec.crop =
        BandCrop(width, from.camera.height, spec.output_from_fragment,
                 -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
    std::vector<Placed> placed = {{spec, rays}};
    mosaic::Layout layout =
        BaseLayout(sequence_file, ground, options.cell_px, options.views_per_ray);
    FinishLayout(placed, 1, &layout);
    return layout;
  };
  double res = options.ground_resolution > 0 ? options.ground_resolution : ground.res;
  mosaic::Layout layout = build(res);
  if (options.height > 0) {
    res = ResolutionForHeight(res, options.height, [&](double r) { return build(r).height; });
    layout = build(res);
    layout.height = std::min(layout.height, options.height);  // crop the band to the target
  }
  mosaic::ValidateLayout(layout);
  GeneratedLayout result;
  result.layout = layout;
  result.summary = {{"kind", "strip"},
                    {"strip", options.kind == Transition::kXslit ? "xslit" : "pushbroom"},
                    {"sequence", layout.sequence.string()},
                    {"views", sequence.views.size()},
                    {"plane", PlaneJson(ground.estimate)},
                    {"ground_resolution_m", res},
                    {"output", {{"width", layout.width}, {"height", layout.height}}}};
  return result;
}

}  // namespace rayspace::apps

// --- Turntable layouts (omni, neocubist) ----------------------------------------

namespace rayspace::apps {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A turntable sequence: its axis and centre, and where each view stands on it.
struct Turntable {
  std::string where;
  calib::Sequence sequence;
  calib::PlaneEstimate plane;  // the layout's radiance.plane
  Eigen::Vector3d centre, axis;
  Eigen::Vector3d e1, e2;  // basis across the axis: azimuth = atan2(e2 . r, e1 . r)

  Eigen::Vector3d Radial(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d w = p - centre;
    return w - w.dot(axis) * axis;
  }
  double Azimuth(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d r = Radial(p);
    return std::atan2(e2.dot(r), e1.dot(r));
  }
};

std::string ViewName(const calib::Sequence& sequence, size_t i) {
  return "views[" + std::to_string(i) + "] (\"" + sequence.views[i].id + "\")";
}

Turntable MakeTurntable(const fs::path& file, size_t min_views, const std::string& kind) {
  Turntable t;
  t.where = file.string();
  t.sequence = calib::LoadSequence(file);
  const calib::Sequence& sequence = t.sequence;
  if (sequence.views.size() < min_views) {
    throw InputError(t.where + ": views: " + kind + " needs at least " + std::to_string(min_views) +
                     " views of the turntable, the sequence has " +
                     std::to_string(sequence.views.size()));
  }
  const std::string flight = t.where +
                             ": the views look the same way (a flight), not from around "
                             "an object: `" +
                             kind +
                             "` needs a turntable sequence (for a flight use `rayspace layout "
                             "panorama` or `strip`)";
  if (sequence.kind == calib::SequenceKind::kFlightPath) throw InputError(flight);
  if (sequence.turntable) {
    t.centre = sequence.turntable->center;
    t.axis = sequence.turntable->axis.normalized();
  } else {
    const calib::PlaneEstimate cameras = calib::EstimateDominantPlane(sequence, false);
    if (cameras.source != "turntable") throw InputError(flight);
    t.centre = cameras.plane.point;
    t.axis = cameras.plane.normal.normalized();
  }
  t.plane = calib::EstimateDominantPlane(sequence);
  glc::PlaneBasis(t.axis, &t.e1, &t.e2);
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    const calib::Camera& camera = sequence.views[i].camera;
    if (!calib::WorldToPixel(camera, t.centre)) {
      std::ostringstream message;
      message << t.where << ": " << ViewName(sequence, i) << ": the turntable centre ("
              << t.centre.transpose() << ") is outside its image: every view must look at the "
              << "object on the turntable";
      throw InputError(message.str());
    }
    if (!(t.Radial(calib::CameraCenter(camera)).norm() > 0)) {
      throw InputError(t.where + ": " + ViewName(sequence, i) +
                       ": the camera stands on the turntable axis");
    }
  }
  return t;
}

// The scene point seen at `pixel` of view i: its depth map (the median of the
// non-zero depths in a 5x5 window), else none.
std::optional<Eigen::Vector3d> DepthPoint(const calib::View& view, const Eigen::Vector2d& pixel) {
  if (!view.depth) return std::nullopt;
  const cv::Mat depth = io::ReadImage(*view.depth, io::PixelType::kFloat);
  const int px = static_cast<int>(std::lround(pixel.x())),
            py = static_cast<int>(std::lround(pixel.y()));
  std::vector<float> values;
  for (int y = std::max(0, py - 2); y <= std::min(depth.rows - 1, py + 2); ++y) {
    for (int x = std::max(0, px - 2); x <= std::min(depth.cols - 1, px + 2); ++x) {
      const float z = depth.ptr<float>(y)[x * depth.channels()];
      if (std::isfinite(z) && z > 0) values.push_back(z);
    }
  }
  if (values.empty()) return std::nullopt;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  const double z = values[values.size() / 2];
  const glc::Ray ray = calib::PixelToRay(view.camera, pixel);
  const Eigen::Vector3d axis = calib::OpticalAxis(view.camera);
  return ray.origin + z / ray.direction.dot(axis) * ray.direction;
}

// The first point of a ray at distance `radius` from the turntable axis.
std::optional<Eigen::Vector3d> PointAtRadius(const Turntable& t, const glc::Ray& ray,
                                             double radius) {
  const Eigen::Vector3d d = ray.direction.normalized();
  const Eigen::Vector3d rw = t.Radial(ray.origin);
  const Eigen::Vector3d rd = d - d.dot(t.axis) * t.axis;
  const double a = rd.squaredNorm(), b = 2 * rw.dot(rd), c = rw.squaredNorm() - radius * radius;
  const double discriminant = b * b - 4 * a * c;
  if (!(a > 1e-12) || discriminant < 0) return std::nullopt;
  const double root = std::sqrt(discriminant);
  for (const double s : {(-b - root) / (2 * a), (-b + root) / (2 * a)}) {
    if (s > 0) return Eigen::Vector3d(ray.origin + s * d);
  }
  return std::nullopt;
}

Eigen::Vector2d Principal(const calib::Camera& camera) {
  return {camera.intrinsics.cx, camera.intrinsics.cy};
}

// Builds the mesh of a generated layout and checks its tiling: an unusable layout
// fails here, and the summary says what render will find.
nlohmann::json CheckGenerated(const mosaic::Layout& layout, const calib::Sequence& sequence,
                              mosaic::RayMesh* mesh_out = nullptr) {
  mosaic::RayMesh mesh = mosaic::BuildMesh(layout, sequence);
  const mosaic::TilingReport report = mosaic::CheckTiling(mesh);
  nlohmann::json out = {{"violations", report.violations.size()},
                        {"covered_triangles", report.covered_triangles},
                        {"uncovered_triangles", report.uncovered_triangles}};
  if (report.seams.edges > 0) {
    out["seams"] = {{"edges", report.seams.edges},
                    {"max_angle_deg", report.seams.max_angle_deg},
                    {"max_line_distance", report.seams.max_line_distance}};
  }
  if (mesh_out) *mesh_out = std::move(mesh);
  return out;
}

}  // namespace

double DirectionAzimuthSpanDeg(const mosaic::RayMesh& mesh, const Eigen::Vector3d& axis) {
  Eigen::Vector3d e1, e2;
  glc::PlaneBasis(axis.normalized(), &e1, &e2);
  const int row = mesh.cells_y / 2;
  double previous = 0, unwrapped = 0, lo = 0, hi = 0;
  bool first = true;
  for (int i = 0; i <= mesh.cells_x; ++i) {
    const int v = mosaic::VertexIndex(mesh, i, row);
    if (!mesh.vertices[v].covered) continue;
    const glc::Ray ray = glc::FromTwoPlane(mosaic::FrameAt(mesh, mosaic::VertexFrameIndex(mesh, v)),
                                           mesh.vertices[v].stuv);
    const double azimuth = std::atan2(e2.dot(ray.direction), e1.dot(ray.direction));
    if (first) {
      unwrapped = lo = hi = azimuth;
      first = false;
    } else {
      double step = azimuth - previous;
      step -= 2 * kPi * std::round(step / (2 * kPi));
      unwrapped += step;
      lo = std::min(lo, unwrapped);
      hi = std::max(hi, unwrapped);
    }
    previous = azimuth;
  }
  return (hi - lo) * 180 / kPi;
}

GeneratedLayout MakeOmniLayout(const fs::path& sequence_file, const OmniOptions& options) {
  if (!(std::isfinite(options.radius) && options.radius >= 0)) {
    throw InputError("--radius: must be > 0 metres (or 0 = from the depth maps)");
  }
  if (!(options.transition_fraction >= 0 && options.transition_fraction < 1)) {
    throw InputError("--transition-width: must be in [0, 1)");
  }
  if (options.cell_px < 1) throw InputError("--cell: must be at least 1");
  if (options.views_per_ray < 1) throw InputError("--views-per-ray: must be at least 1");
  const Turntable t = MakeTurntable(sequence_file, 3, "omni");
  const calib::Sequence& sequence = t.sequence;
  const int n = static_cast<int>(sequence.views.size());

  // Azimuth sense: the way each camera's image x axis turns around the axis.
  double sense_sum = 0;
  std::vector<double> sense(n);
  for (int i = 0; i < n; ++i) {
    const calib::Camera& camera = sequence.views[i].camera;
    const Eigen::Vector3d tangent = t.axis.cross(t.Radial(calib::CameraCenter(camera)));
    sense[i] = camera.world_from_cam.linear().col(0).dot(tangent.normalized());
    sense_sum += sense[i];
  }
  const double s = sense_sum >= 0 ? 1.0 : -1.0;
  for (int i = 0; i < n; ++i) {
    if (!(s * sense[i] > 0.5)) {
      throw InputError(t.where + ": " + ViewName(sequence, i) +
                       ": its image x axis does not follow the turntable's turn like the other "
                       "views' (rolled or mirrored camera)");
    }
  }
  int start = 0;
  if (!options.start_view.empty()) {
    start = -1;
    for (int i = 0; i < n; ++i) {
      if (sequence.views[i].id == options.start_view) start = i;
    }
    if (start < 0) {
      throw InputError("--start: no view \"" + options.start_view + "\" in " + t.where);
    }
  }
  // Views in the order of the turn from the start view.
  const double a0 = s * t.Azimuth(calib::CameraCenter(sequence.views[start].camera));
  std::vector<std::pair<double, int>> by_azimuth;
  for (int i = 0; i < n; ++i) {
    double a = s * t.Azimuth(calib::CameraCenter(sequence.views[i].camera)) - a0;
    a -= 2 * kPi * std::floor(a / (2 * kPi));
    if (i == start) a = 0;
    by_azimuth.push_back({a, i});
  }
  std::sort(by_azimuth.begin(), by_azimuth.end());
  std::vector<int> order;
  for (const auto& entry : by_azimuth) order.push_back(entry.second);
  for (int k = 0; k < n; ++k) {
    const double next = k + 1 < n ? by_azimuth[k + 1].first : 2 * kPi;
    if (next - by_azimuth[k].first < 1e-6) {
      throw InputError(t.where + ": " + ViewName(sequence, order[k]) + " and " +
                       ViewName(sequence, order[(k + 1) % n]) +
                       " look from the same azimuth: an omni-perspective image shows each side "
                       "once (drop one of them)");
    }
  }

  // The joining radius.
  double radius = options.radius;
  std::string radius_source = "--radius";
  if (radius == 0) {
    std::vector<double> radii;
    for (int i = 0; i < n; ++i) {
      const calib::View& view = sequence.views[i];
      if (auto p = DepthPoint(view, Principal(view.camera))) radii.push_back(t.Radial(*p).norm());
    }
    if (radii.empty()) {
      throw InputError(t.where +
                       ": no depth maps to find the object's radius: give --radius (metres from "
                       "the turntable axis where neighbouring strips join)");
    }
    std::nth_element(radii.begin(), radii.begin() + radii.size() / 2, radii.end());
    radius = radii[radii.size() / 2];
    radius_source = "median depth at the views' principal points";
  }

  // Join points and pitches (pixels) between neighbours k, k+1 (cyclic).
  std::vector<Eigen::Vector3d> join(n);
  for (int k = 0; k < n; ++k) {
    const calib::View& view = sequence.views[order[k]];
    const auto p = PointAtRadius(t, calib::PixelToRay(view.camera, Principal(view.camera)), radius);
    if (!p) {
      std::ostringstream message;
      message << t.where << ": " << ViewName(sequence, order[k])
              << ": its optical axis does not come within " << radius
              << " m of the turntable axis (--radius)";
      throw InputError(message.str());
    }
    join[k] = *p;
  }
  std::vector<int> cells(n);  // pitch in mesh cells, k -> k+1 (the last: the closing gap)
  std::vector<double> pitch_px(n);
  for (int k = 0; k < n; ++k) {
    const int a = order[k], b = order[(k + 1) % n];
    const calib::Camera& ca = sequence.views[a].camera;
    const calib::Camera& cb = sequence.views[b].camera;
    const auto in_a = calib::WorldToPixel(ca, join[(k + 1) % n]);
    const auto in_b = calib::WorldToPixel(cb, join[k]);
    const bool faces =
        t.Radial(join[(k + 1) % n]).dot(calib::CameraCenter(ca) - join[(k + 1) % n]) > 0 &&
        t.Radial(join[k]).dot(calib::CameraCenter(cb) - join[k]) > 0;
    if (!in_a || !in_b || !faces) {
      std::ostringstream message;
      message << t.where << ": " << ViewName(sequence, a) << " and " << ViewName(sequence, b)
              << " do not overlap: neither sees the other's side of the object (the point at "
              << radius << " m from the axis on its optical axis); use more views";
      throw InputError(message.str());
    }
    const double pitch = 0.5 * ((in_a->x() - ca.intrinsics.cx) + (cb.intrinsics.cx - in_b->x()));
    pitch_px[k] = pitch;
    cells[k] = static_cast<int>(std::lround(pitch / options.cell_px));
    if (cells[k] < 1) {
      std::ostringstream message;
      message << t.where << ": " << ViewName(sequence, a) << " and " << ViewName(sequence, b)
              << ": their strips are " << pitch << " px apart, less than one mesh cell ("
              << options.cell_px << " px): use a smaller --cell";
      throw InputError(message.str());
    }
  }

  // Output columns: x_k = principal column of the k-th view, on a vertex column.
  const double c = options.cell_px;
  const int left_cells = cells[n - 1] / 2, right_cells = cells[n - 1] - left_cells;
  std::vector<double> x(n);
  x[0] = -0.5 + left_cells * c;
  for (int k = 1; k < n; ++k) x[k] = x[k - 1] + cells[k - 1] * c;
  const double right_edge = x[n - 1] + right_cells * c;
  mosaic::Layout layout = mosaic::Layout{};
  layout.where = "generated layout";
  layout.sequence = fs::absolute(sequence_file).lexically_normal();
  layout.cell_px = options.cell_px;
  layout.radiance.proxy = mosaic::ProxyChoice::kAuto;
  layout.radiance.plane = t.plane.plane;
  layout.radiance.views = options.views_per_ray;
  layout.width = static_cast<int>(std::lround(right_edge + 0.5));

  // Rows every view covers, the first view's rows kept.
  const calib::Camera& first = sequence.views[order[0]].camera;
  double y_lo = -std::numeric_limits<double>::infinity(), y_hi = -y_lo;
  std::vector<Eigen::Vector2d> translate(n);
  for (int k = 0; k < n; ++k) {
    const calib::Camera& camera = sequence.views[order[k]].camera;
    translate[k] = {std::round(x[k] - camera.intrinsics.cx),
                    std::round(first.intrinsics.cy - camera.intrinsics.cy)};
    y_lo = std::max(y_lo, translate[k].y() - 0.5);
    y_hi = std::min(y_hi, translate[k].y() + camera.height - 0.5);
  }
  layout.height = static_cast<int>(std::floor(y_hi - y_lo));
  const double f = options.transition_fraction;
  nlohmann::json views_json = nlohmann::json::array();
  for (int k = 0; k < n; ++k) {
    const calib::View& view = sequence.views[order[k]];
    const double left = k == 0 ? -0.5 : x[k] - cells[k - 1] * c * (1 + f) / 2;
    const double right = k == n - 1 ? right_edge : x[k] + cells[k] * c * (1 + f) / 2;
    const double x0 = left - translate[k].x(), x1 = right - translate[k].x();
    if (x0 < -0.5 || x1 > view.camera.width - 0.5) {
      const int other = order[x0 < -0.5 ? (k + n - 1) % n : (k + 1) % n];
      std::ostringstream message;
      message << t.where << ": " << ViewName(sequence, order[k]) << " and "
              << ViewName(sequence, other) << " do not overlap enough: the strip between them ("
              << (x0 < -0.5 ? pitch_px[(k + n - 1) % n] : pitch_px[k])
              << " px with its transition) does not fit in the view's image; use more views";
      throw InputError(message.str());
    }
    mosaic::FragmentSpec spec;
    spec.name = "view" + view.id;
    spec.kind = mosaic::FragmentKind::kView;
    spec.view = view.id;
    spec.output_from_fragment =
        mosaic::MakePlacement(translate[k] - Eigen::Vector2d(0, y_lo + 0.5));
    spec.crop = {
        {x0, -0.5}, {x1, -0.5}, {x1, view.camera.height - 0.5}, {x0, view.camera.height - 0.5}};
    layout.fragments.push_back(spec);
    const double azimuth = s * t.Azimuth(calib::CameraCenter(view.camera)) - a0;
    views_json.push_back(
        {{"view", view.id},
         {"x", x[k]},
         {"azimuth_deg", (azimuth - 2 * kPi * std::floor(azimuth / (2 * kPi) + 1e-12)) * 180 / kPi},
         {"pitch_px", pitch_px[k]}});
  }
  // Frames: one per neighbour pair; each next normal the mirror image of the
  // previous one across the plane of the shared view's principal column.
  Eigen::Vector3d normal = (calib::OpticalAxis(sequence.views[order[0]].camera) +
                            calib::OpticalAxis(sequence.views[order[1]].camera))
                               .normalized();
  for (int k = 0; k + 1 < n; ++k) {
    if (k > 0) {
      const Eigen::Vector3d m =
          sequence.views[order[k]].camera.world_from_cam.linear().col(0).normalized();
      normal = (normal - 2 * normal.dot(m) * m).normalized();
    }
    const Eigen::Vector3d origin = 0.5 * (calib::CameraCenter(sequence.views[order[k]].camera) +
                                          calib::CameraCenter(sequence.views[order[k + 1]].camera));
    double spacing = (t.centre - origin).dot(normal);
    if (!(spacing > 0)) spacing = (t.centre - origin).norm();
    mosaic::ColumnFrameSpec frame;
    frame.x_begin = k == 0 ? -0.5 : x[k];
    frame.x_end = k + 2 == n ? layout.width - 0.5 : x[k + 1];
    frame.frame = {origin, normal, spacing};
    layout.frames.push_back(frame);
  }
  mosaic::ValidateLayout(layout);
  mosaic::RayMesh mesh;
  const nlohmann::json tiling = CheckGenerated(layout, sequence, &mesh);

  GeneratedLayout result;
  result.layout = layout;
  result.summary = {{"kind", "omni"},
                    {"sequence", layout.sequence.string()},
                    {"views", views_json},
                    {"axis",
                     {{"centre", {t.centre.x(), t.centre.y(), t.centre.z()}},
                      {"axis", {t.axis.x(), t.axis.y(), t.axis.z()}}}},
                    {"radius_m", radius},
                    {"radius_source", radius_source},
                    {"plane", PlaneJson(t.plane)},
                    {"frames", layout.frames.size()},
                    {"direction_azimuth_span_deg", DirectionAzimuthSpanDeg(mesh, t.axis)},
                    {"tiling", tiling},
                    {"output", {{"width", layout.width}, {"height", layout.height}}}};
  return result;
}

NeocubistRegion ParseNeocubistRegion(const std::string& text, const std::string& where) {
  NeocubistRegion region;
  std::string rest = text;
  const size_t eq = rest.find('=');
  if (eq != std::string::npos) {
    region.name = rest.substr(0, eq);
    rest = rest.substr(eq + 1);
  }
  const size_t colon = rest.rfind(':');
  const std::string expected = where +
                               ": expected [NAME=]VIEW:X0,Y0,X1,Y1 (a rectangle in the "
                               "view's pixels), got \"" +
                               text + "\"";
  if (colon == std::string::npos || colon == 0) throw InputError(expected);
  region.view = rest.substr(0, colon);
  std::istringstream numbers(rest.substr(colon + 1));
  double v[4];
  for (int i = 0; i < 4; ++i) {
    if (!(numbers >> v[i]) || !std::isfinite(v[i])) throw InputError(expected);
    if (i < 3 && (numbers.get() != ',')) throw InputError(expected);
  }
  if (numbers.peek() != std::char_traits<char>::eof()) throw InputError(expected);
  if (!(v[2] > v[0] && v[3] > v[1])) {
    throw InputError(where + ": \"" + text + "\": X1 > X0 and Y1 > Y0 expected");
  }
  region.box = Eigen::AlignedBox2d(Eigen::Vector2d(v[0], v[1]), Eigen::Vector2d(v[2], v[3]));
  return region;
}

namespace {

// The output rectangle minus the holes, as rectangles (vertical slabs between the
// holes' x edges, cut where holes cross them; neighbours with equal rows merged).
std::vector<Eigen::AlignedBox2d> RectangleMinusHoles(
    const Eigen::AlignedBox2d& outer, const std::vector<Eigen::AlignedBox2d>& holes) {
  std::vector<double> xs = {outer.min().x(), outer.max().x()};
  for (const auto& h : holes) {
    xs.push_back(std::clamp(h.min().x(), outer.min().x(), outer.max().x()));
    xs.push_back(std::clamp(h.max().x(), outer.min().x(), outer.max().x()));
  }
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::vector<Eigen::AlignedBox2d> out;
  for (size_t i = 0; i + 1 < xs.size(); ++i) {
    const double mid = 0.5 * (xs[i] + xs[i + 1]);
    std::vector<std::pair<double, double>> cut;
    for (const auto& h : holes) {
      if (h.min().x() < mid && mid < h.max().x()) cut.push_back({h.min().y(), h.max().y()});
    }
    std::sort(cut.begin(), cut.end());
    double y = outer.min().y();
    std::vector<std::pair<double, double>> rows;
    for (const auto& [a, b] : cut) {
      if (a > y) rows.push_back({y, a});
      y = std::max(y, b);
    }
    if (y < outer.max().y()) rows.push_back({y, outer.max().y()});
    for (const auto& [a, b] : rows) {
      const Eigen::AlignedBox2d box(Eigen::Vector2d(xs[i], a), Eigen::Vector2d(xs[i + 1], b));
      bool merged = false;
      for (auto& previous : out) {
        if (previous.max().x() == box.min().x() && previous.min().y() == a &&
            previous.max().y() == b) {
          previous.extend(box);
          merged = true;
          break;
        }
      }
      if (!merged) out.push_back(box);
    }
  }
  return out;
}

std::vector<Eigen::Vector2d> BoxPolygon(const Eigen::AlignedBox2d& box) {
  return {box.min(), {box.max().x(), box.min().y()}, box.max(), {box.min().x(), box.max().y()}};
}

int FindView(const calib::Sequence& sequence, const std::string& id, const std::string& what,
             const std::string& where) {
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    if (sequence.views[i].id == id) return static_cast<int>(i);
  }
  throw InputError(what + ": no view \"" + id + "\" in " + where);
}

}  // namespace

GeneratedLayout MakeNeocubistLayout(const fs::path& sequence_file,
                                    const NeocubistOptions& options) {
  if (!(std::isfinite(options.blend_px) && options.blend_px >= 0)) {
    throw InputError("--blend: must be >= 0 pixels");
  }
  if (options.cell_px < 1) throw InputError("--cell: must be at least 1");
  if (options.views_per_ray < 1) throw InputError("--views-per-ray: must be at least 1");
  if (options.regions.empty()) throw InputError("--region: give at least one region");
  const Turntable t = MakeTurntable(sequence_file, 2, "neocubist");
  const calib::Sequence& sequence = t.sequence;
  const int base =
      options.base_view.empty() ? 0 : FindView(sequence, options.base_view, "--base", t.where);
  const calib::Camera& base_camera = sequence.views[base].camera;
  const Eigen::AlignedBox2d output(
      Eigen::Vector2d(-0.5, -0.5),
      Eigen::Vector2d(base_camera.width - 0.5, base_camera.height - 0.5));
  const double half = options.blend_px / 2;
  mosaic::Layout layout;
  layout.where = "generated layout";
  layout.sequence = fs::absolute(sequence_file).lexically_normal();
  layout.width = base_camera.width;
  layout.height = base_camera.height;
  layout.cell_px = options.cell_px;
  layout.radiance.proxy = mosaic::ProxyChoice::kAuto;
  layout.radiance.plane = t.plane.plane;
  layout.radiance.views = options.views_per_ray;

  std::vector<mosaic::FragmentSpec> regions;
  std::vector<Eigen::AlignedBox2d> holes, grown_placed;
  nlohmann::json regions_json = nlohmann::json::array();
  for (size_t r = 0; r < options.regions.size(); ++r) {
    const NeocubistRegion& region = options.regions[r];
    const std::string name = region.name.empty() ? "region" + std::to_string(r) : region.name;
    const std::string what = "--region " + name;
    const int index = FindView(sequence, region.view, what, t.where);
    const calib::View& view = sequence.views[index];
    const Eigen::AlignedBox2d frame_box(
        Eigen::Vector2d(-0.5, -0.5),
        Eigen::Vector2d(view.camera.width - 0.5, view.camera.height - 0.5));
    Eigen::AlignedBox2d grown(region.box.min().array() - half, region.box.max().array() + half);
    if (!frame_box.contains(grown)) {
      throw InputError(what + ": the rectangle (grown by half the blend, " + std::to_string(half) +
                       " px) leaves view \"" + view.id + "\"'s " +
                       std::to_string(view.camera.width) + " x " +
                       std::to_string(view.camera.height) + " image");
    }
    if (!(region.box.sizes().minCoeff() > options.blend_px)) {
      throw InputError(what + ": the rectangle must be wider and taller than the blend (--blend " +
                       std::to_string(options.blend_px) + " px)");
    }
    // Anchor: the scene point at the region's centre.
    const Eigen::Vector2d centre = region.box.center();
    std::optional<Eigen::Vector3d> anchor = DepthPoint(view, centre);
    std::string anchor_source = "depth map";
    if (!anchor) {
      // The point of the centre ray nearest the turntable axis.
      const glc::Ray ray = calib::PixelToRay(view.camera, centre);
      const Eigen::Vector3d d = ray.direction.normalized();
      const Eigen::Vector3d w = ray.origin - t.centre;
      const double dd = d.dot(t.axis);
      const double denominator = 1 - dd * dd;
      const double s =
          denominator > 1e-9 ? (dd * w.dot(t.axis) - w.dot(d)) / denominator : -w.dot(d);
      anchor = ray.origin + s * d;
      anchor_source = "nearest the turntable axis (no depth map)";
    }
    const auto in_base = calib::WorldToPixel(base_camera, *anchor);
    if (!in_base) {
      throw InputError(what + ": the base view \"" + sequence.views[base].id +
                       "\" does not see the region's anchor (the scene point at its centre)");
    }
    const Eigen::Vector2d shift = (*in_base - centre).array().round().matrix();
    const Eigen::AlignedBox2d placed(region.box.min() + shift, region.box.max() + shift);
    const Eigen::AlignedBox2d placed_grown(grown.min() + shift, grown.max() + shift);
    if (!output.contains(placed)) {
      std::ostringstream message;
      message << what << ": placed where the base view sees its anchor (shifted by " << shift.x()
              << ", " << shift.y() << " px), the rectangle leaves the " << layout.width << " x "
              << layout.height << " output";
      throw InputError(message.str());
    }
    for (size_t q = 0; q < grown_placed.size(); ++q) {
      if (grown_placed[q].intersects(placed_grown)) {
        throw InputError(what + ": overlaps " + regions[q].name +
                         " once placed (with the blend band): regions must be apart");
      }
    }
    grown_placed.push_back(placed_grown);
    holes.emplace_back(placed.min().array() + half, placed.max().array() - half);
    mosaic::FragmentSpec spec;
    spec.name = name;
    spec.kind = mosaic::FragmentKind::kView;
    spec.view = view.id;
    spec.crop = BoxPolygon(grown);
    spec.output_from_fragment = mosaic::MakePlacement(shift);
    regions.push_back(spec);
    regions_json.push_back({{"name", name},
                            {"view", view.id},
                            {"anchor", {anchor->x(), anchor->y(), anchor->z()}},
                            {"anchor_source", anchor_source},
                            {"translate", {shift.x(), shift.y()}}});
  }
  const std::vector<Eigen::AlignedBox2d> pieces = RectangleMinusHoles(output, holes);
  for (size_t i = 0; i < pieces.size(); ++i) {
    mosaic::FragmentSpec spec;
    spec.name = pieces.size() == 1 ? "base" : "base" + std::to_string(i);
    spec.kind = mosaic::FragmentKind::kView;
    spec.view = sequence.views[base].id;
    spec.crop = BoxPolygon(pieces[i]);
    layout.fragments.push_back(spec);
  }
  for (const auto& spec : regions) layout.fragments.push_back(spec);
  // Rays of a blend band that the views do not see (sky) take the base view's
  // background: the colour of its top-left pixel.
  if (options.background_from_base) {
    const cv::Mat image = io::ReadImage(sequence.views[base].image, io::PixelType::kFloat);
    const float* corner = image.ptr<float>(0);
    layout.uncovered_transparent = false;
    for (int k = 0; k < 3; ++k) {
      layout.uncovered_rgb[k] = std::clamp(corner[std::min(k, image.channels() - 1)], 0.0f, 1.0f);
    }
  }
  mosaic::ValidateLayout(layout);
  nlohmann::json tiling;
  try {
    tiling = CheckGenerated(layout, sequence);
  } catch (const InputError& error) {
    const std::string text = error.what();
    if (text.find("frame's normal") == std::string::npos &&
        text.find("too many directions") == std::string::npos) {
      throw;
    }
    throw InputError(t.where +
                     ": the regions' views and the base view cannot share one two-plane "
                     "frame (choose views within about 90 degrees of the base view): " +
                     text);
  }
  GeneratedLayout result;
  result.layout = layout;
  result.summary = {{"kind", "neocubist"},
                    {"sequence", layout.sequence.string()},
                    {"base", sequence.views[base].id},
                    {"regions", regions_json},
                    {"base_pieces", pieces.size()},
                    {"blend_px", options.blend_px},
                    {"plane", PlaneJson(t.plane)},
                    {"tiling", tiling},
                    {"output", {{"width", layout.width}, {"height", layout.height}}}};
  return result;
}

}  // namespace rayspace::apps

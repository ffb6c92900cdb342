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
#include "mosaic/fragment.h"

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
        mosaic::FragmentSpec spec = StripSpec(
            std::string(options.transition == Transition::kXslit ? "xslit" : "pushbroom") +
                std::to_string(j),
            options.transition, from, to, width, from.camera.height, distance);
        const mosaic::Fragment fragment = ResolveStrip(spec, sequence, sequence_file);
        const RayAt rays = StripRays(fragment);
        spec.output_from_fragment =
            FitPlacement(ground, rays, Eigen::Vector2d(0, 0),
                         Eigen::Vector2d(width - 1, from.camera.height - 1), spec.name);
        spec.crop = BandCrop(width, from.camera.height, spec.output_from_fragment,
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

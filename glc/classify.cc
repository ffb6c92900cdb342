#include "glc/classify.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/error.h"

namespace rayspace::glc {
namespace {

using Eigen::Matrix2d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kEps = std::numeric_limits<double>::epsilon();
// Rounding of an input coordinate of magnitude P is taken as kRoundingFactor * eps * P:
// a few dozen operations (frame changes, differences) each add up to one ulp.
constexpr double kRoundingFactor = 64.0;

double Det(const Matrix2d& m) { return m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0); }

// det(X + l Y) = a l^2 + b l + c.
struct Quadratic {
  double a, b, c;
};
Quadratic DetPencil(const Matrix2d& x, const Matrix2d& y) {
  return {Det(y), x(0, 0) * y(1, 1) + y(0, 0) * x(1, 1) - x(0, 1) * y(1, 0) - y(0, 1) * x(1, 0),
          Det(x)};
}

// sigma_min / sigma_max of the 4x2 matrix [x; y] (x, y stacked). The product of the
// singular values is the root sum of squares of all 2x2 minors (Cauchy-Binet),
// computed directly so that a rank-1 matrix gives a ratio at the rounding level
// (forming the Gram matrix would square it).
double SingularRatio(const Matrix2d& x, const Matrix2d& y) {
  Eigen::Matrix<double, 4, 2> w;
  w << x, y;
  double minors = 0.0;
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      const double minor = w(i, 0) * w(j, 1) - w(i, 1) * w(j, 0);
      minors += minor * minor;
    }
  }
  const double product = std::sqrt(minors);  // sigma_1 sigma_2
  const double sum = w.squaredNorm();        // sigma_1^2 + sigma_2^2
  if (!(sum > 0)) return 0.0;
  const double largest_sq =
      0.5 * (sum + std::sqrt(std::max(0.0, sum * sum - 4.0 * product * product)));
  return product / largest_sq;
}

// A unit vector spanning the null space of the (nearly) rank-1 matrix m.
Vector2d NullVector(const Matrix2d& m) {
  const Vector2d from_row0(-m(0, 1), m(0, 0));
  const Vector2d from_row1(-m(1, 1), m(1, 0));
  const Vector2d v = from_row0.squaredNorm() >= from_row1.squaredNorm() ? from_row0 : from_row1;
  const double n = v.norm();
  return n > 0 ? Vector2d(v / n) : Vector2d(1, 0);
}

// A unit vector spanning the range of the (nearly) rank-1 matrix m.
Vector2d RangeVector(const Matrix2d& m) {
  const Vector2d v = m.col(0).squaredNorm() >= m.col(1).squaredNorm() ? m.col(0) : m.col(1);
  const double n = v.norm();
  return n > 0 ? Vector2d(v / n) : Vector2d(1, 0);
}

// The generators in a frame whose z axis is the planes' normal (glc.frame
// coordinates): position at depth 0 and slope per unit depth.
struct Bundle {
  std::array<Vector2d, 3> position;
  std::array<Vector2d, 3> slope;
  Vector2d mean_position, mean_slope;
};

Vector3d FramePointAtDepth(const Bundle& bundle, double z) {
  const Vector2d c = bundle.mean_position + z * bundle.mean_slope;
  return Vector3d(c.x(), c.y(), z);
}

Vector3d WorldDirection(const TwoPlaneFrame& frame, const Vector2d& in_plane) {
  return (frame.world_from_frame.linear() * Vector3d(in_plane.x(), in_plane.y(), 0.0)).normalized();
}

Line SlitAt(const Glc& glc, const Bundle& bundle, double z, const Vector2d& direction) {
  return {WorldFromFrame(glc.frame, FramePointAtDepth(bundle, z)),
          WorldDirection(glc.frame, direction)};
}

}  // namespace

std::string_view ToString(GlcType type) {
  switch (type) {
    case GlcType::kPinhole:
      return "pinhole";
    case GlcType::kOrthographic:
      return "orthographic";
    case GlcType::kPushbroom:
      return "pushbroom";
    case GlcType::kXslit:
      return "xslit";
    case GlcType::kPencil:
      return "pencil";
    case GlcType::kTwistedOrthographic:
      return "twisted_orthographic";
    case GlcType::kBilinear:
      return "bilinear";
    case GlcType::kEpi:
      return "epi";
  }
  return "unknown";
}

std::optional<GlcType> GlcTypeFromString(std::string_view name) {
  for (GlcType type : kAllGlcTypes) {
    if (ToString(type) == name) return type;
  }
  return std::nullopt;
}

std::array<NamedDecision, 7> NamedDecisions(const Classification& c) {
  return {{{"direction_spread", &c.direction_spread},
           {"waist", &c.waist},
           {"collinear", &c.collinear},
           {"singular_pencil", &c.singular_pencil},
           {"edge_parallel", &c.edge_parallel},
           {"double_root", &c.double_root},
           {"zero_root", &c.zero_root}}};
}

TypeMargin ClassificationMargin(const Classification& c) {
  TypeMargin result;
  for (const NamedDecision& named : NamedDecisions(c)) {
    const Decision& d = *named.decision;
    if (!(d.tolerance > 0)) continue;  // not reached
    const double m = d.Margin();
    const double clearance =
        d.IsZero() ? (m > 0 ? 1.0 / m : std::numeric_limits<double>::infinity()) : m;
    if (result.decision.empty() || clearance < result.margin) {
      result.margin = clearance;
      result.decision = named.name;
    }
  }
  return result;
}

std::optional<Classification> TryClassify(const Glc& glc) {
  Classification result;
  // --- 1. Positions at frame depth 0 and slopes; rounding levels. ---------------
  Bundle bundle;
  double coordinate_magnitude = 0.0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector4d& r = glc.rays[i];
    if (!r.allFinite()) return std::nullopt;
    coordinate_magnitude = std::max(coordinate_magnitude, r.cwiseAbs().maxCoeff());
    bundle.position[i] = r.tail<2>();
    bundle.slope[i] = r.head<2>() - r.tail<2>();
  }
  bundle.mean_position = (bundle.position[0] + bundle.position[1] + bundle.position[2]) / 3.0;
  bundle.mean_slope = (bundle.slope[0] + bundle.slope[1] + bundle.slope[2]) / 3.0;
  double slope_magnitude = 0.0;
  for (const Vector2d& d : bundle.slope) {
    slope_magnitude = std::max(slope_magnitude, d.cwiseAbs().maxCoeff());
  }

  // Generator differences in an orthonormal basis of the sum-zero space of the
  // three generators: permuting the generators changes these 2x2 matrices by an
  // orthogonal factor only, so every norm and singular-value ratio below is
  // invariant under permutation (and the mean drops out).
  const double q1 = 1.0 / std::sqrt(2.0), q2 = 1.0 / std::sqrt(6.0);
  auto in_basis = [&](const std::array<Vector2d, 3>& x) {
    Matrix2d m;
    m.col(0) = q1 * (x[0] - x[1]);
    m.col(1) = q2 * (x[0] + x[1] - 2.0 * x[2]);
    return m;
  };
  const Matrix2d u0 = in_basis(bundle.position);  // positions at depth 0 (length)
  const Matrix2d d = in_basis(bundle.slope);      // slopes (dimensionless)
  const double span = u0.norm();                  // uv triangle size
  const double spread = d.norm();                 // slope spread

  const double slope_noise = kRoundingFactor * kEps * coordinate_magnitude;

  // --- 2. All slopes equal: orthographic (or no GLC). ------------------------------
  const double slope_scale = 1.0 + slope_magnitude;
  result.direction_spread = {spread / slope_scale, kClassifyTolerance + slope_noise / slope_scale};
  if (result.direction_spread.IsZero()) {
    const double position_noise = kRoundingFactor * kEps * coordinate_magnitude;
    const double shape = span > 0 ? 2.0 * std::abs(Det(u0)) / (span * span) : 0.0;
    result.collinear = {shape, kClassifyTolerance + (span > 0 ? position_noise / span : 1.0)};
    if (result.collinear.IsZero()) return std::nullopt;  // parallel rays in one plane
    result.type = GlcType::kOrthographic;
    result.c = 1.0;
    result.direction = (glc.frame.world_from_frame.linear() *
                        Vector3d(bundle.mean_slope.x(), bundle.mean_slope.y(), 1.0))
                           .normalized();
    return result;
  }

  // --- 3. The waist: the depth where the generator triangle is smallest. ----------
  // |U0 + z D|_F is minimal at z* = -<U0, D> / |D|^2; there <U*, D> = 0.
  const double z_waist = -(u0.cwiseProduct(d)).sum() / (spread * spread);
  const Matrix2d u_waist = u0 + z_waist * d;
  const double waist = u_waist.norm();
  const double position_noise =
      kRoundingFactor * kEps * coordinate_magnitude * (1.0 + std::abs(z_waist));
  const Matrix2d d_hat = d / spread;
  result.waist = {span > 0 ? waist / span : 0.0,
                  kClassifyTolerance + (span > 0 ? position_noise / span : 1.0)};
  if (result.waist.IsZero() || waist <= position_noise) {
    // Every generator passes through one point: a pinhole, unless the slopes are
    // collinear too (then the rays form a flat fan, a 1-parameter family).
    result.collinear = {2.0 * std::abs(Det(d_hat)), kClassifyTolerance + slope_noise / spread};
    if (result.collinear.IsZero()) return std::nullopt;
    result.type = GlcType::kPinhole;
    // In units where the waist is the reference depth: M = I / t, t = 1.
    result.a = 1.0;
    result.b = 2.0;
    result.c = 1.0;
    result.discriminant = 0.0;
    result.root_count = 1;
    result.roots[0] = z_waist;
    result.center = WorldFromFrame(glc.frame, FramePointAtDepth(bundle, z_waist));
    return result;
  }

  // --- 4. Normalised pencil P(l) = U^ + l D^ (both unit norm, orthogonal). ---------
  // Depth z = z_waist + l * depth_unit.
  const Matrix2d u_hat = u_waist / waist;
  const double depth_unit = waist / spread;
  const double tolerance = kClassifyTolerance + position_noise / waist + slope_noise / spread;

  // Collinear generators in ray space: a common right null vector of U^ and D^.
  result.collinear = {SingularRatio(u_hat, d_hat), tolerance};
  if (result.collinear.IsZero()) return std::nullopt;

  // --- 5. Reference depth with the best-conditioned triangle. ----------------------
  // r(l) = |det P(l)| / |P(l)|^2, |P(l)|^2 = 1 + l^2. Its critical points solve
  // -b l^2 + 2 (a - c) l + b = 0 (product of roots -1); also try l = 0, +-1.
  const Quadratic f = DetPencil(u_hat, d_hat);
  auto conditioning = [&](double l) { return std::abs((f.a * l + f.b) * l + f.c) / (1.0 + l * l); };
  double best_l = 0.0, best_r = conditioning(0.0);
  auto consider = [&](double l) {
    l = std::clamp(l, -8.0, 8.0);  // stay near the data: farther, M shrinks like 1/l
    const double r = conditioning(l);
    if (r > best_r) {
      best_r = r;
      best_l = l;
    }
  };
  consider(1.0);
  consider(-1.0);
  if (f.b != 0.0) {
    const double h = f.a - f.c;
    const double root = std::hypot(h, f.b);
    // Stable pair: l1 = (h + sign(h) root) / b, l2 = -1 / l1.
    const double l1 = (h + std::copysign(root, h)) / f.b;
    consider(l1);
    if (l1 != 0.0) consider(-1.0 / l1);
  }

  // EPI: all rays in one plane, i.e. a common left null vector of U^ and D^ (the
  // triangle is a segment at every depth).
  const double left_ratio = SingularRatio(u_hat.transpose(), d_hat.transpose());
  result.singular_pencil = {std::min(left_ratio, 2.0 * best_r), tolerance};
  if (result.singular_pencil.IsZero()) {
    result.type = GlcType::kEpi;
    return result;
  }

  // --- 6. The affine direction field M at the reference depth. ---------------------
  // Slope offsets = M * position offsets; det(P(l)) vanishes where 1 + (l - l0) e = 0
  // for each eigenvalue e of M.
  const Matrix2d p0 = u_hat + best_l * d_hat;
  const Matrix2d m = d_hat * p0.inverse();
  const double m_norm = m.norm();
  const double mean = 0.5 * m.trace();
  const Matrix2d traceless = m - mean * Matrix2d::Identity();
  const double delta = traceless(0, 0) * traceless(0, 0) + traceless(0, 1) * traceless(1, 0);
  result.a = Det(m);
  result.b = m.trace();
  result.c = 1.0;
  result.discriminant = result.b * result.b - 4.0 * result.a;

  auto depth_of = [&](double eigenvalue) {
    return z_waist + (best_l - 1.0 / eigenvalue) * depth_unit;
  };
  auto set_roots = [&](double z1, double z2, int count) {
    result.root_count = count;
    result.roots = {std::min(z1, z2), std::max(z1, z2)};
    if (count == 1) result.roots = {z1, 0.0};
  };

  result.edge_parallel = {traceless.norm() / m_norm, tolerance};
  if (result.edge_parallel.IsZero()) {
    // M = m I. Not reached for exact data (the waist test catches pinholes and the
    // slope test orthographic cameras) but decided consistently if rounding gets here.
    result.zero_root = {mean / m_norm, tolerance};
    if (result.zero_root.IsZero()) {
      result.type = GlcType::kOrthographic;
      result.direction = (glc.frame.world_from_frame.linear() *
                          Vector3d(bundle.mean_slope.x(), bundle.mean_slope.y(), 1.0))
                             .normalized();
      return result;
    }
    result.type = GlcType::kPinhole;
    const double z = depth_of(mean);
    set_roots(z, z, 1);
    result.center = WorldFromFrame(glc.frame, FramePointAtDepth(bundle, z));
    return result;
  }

  // The eigenvalues are mean +- sqrt(delta).
  result.double_root = {delta / (m_norm * m_norm), 2.0 * tolerance};
  if (result.double_root.IsZero()) {
    // A defective double eigenvalue is known only to the square root of the
    // tolerance (eigenvalues of a Jordan block move as sqrt of a perturbation), so it
    // is zero when its square is below the discriminant's tolerance.
    result.zero_root = {(mean * mean) / (m_norm * m_norm), 2.0 * tolerance};
    if (result.zero_root.IsZero()) {
      result.type = GlcType::kTwistedOrthographic;
      return result;
    }
    result.type = GlcType::kPencil;
    const double z = depth_of(mean);
    set_roots(z, z, 1);
    // At the slit's depth I + t M = -N / mean: the slit runs along N's range.
    result.slits.push_back(SlitAt(glc, bundle, z, RangeVector(traceless)));
    return result;
  }
  if (delta < 0) {
    result.type = GlcType::kBilinear;
    return result;
  }
  const double root_delta = std::sqrt(delta);
  // Stable eigenvalues: the larger in magnitude first, the other from det / it.
  const double big = mean + std::copysign(root_delta, mean == 0.0 ? 1.0 : mean);
  const double small = Det(m) / big;
  result.zero_root = {small / m_norm, tolerance};
  const Vector2d v_big = NullVector(m - big * Matrix2d::Identity());
  const Vector2d v_small = NullVector(m - small * Matrix2d::Identity());
  if (result.zero_root.IsZero()) {
    result.type = GlcType::kPushbroom;
    const double z = depth_of(big);
    set_roots(z, z, 1);
    // I + t M at that depth keeps only the eigenvector of the zero eigenvalue.
    result.slits.push_back(SlitAt(glc, bundle, z, v_small));
    return result;
  }
  result.type = GlcType::kXslit;
  const double z_big = depth_of(big), z_small = depth_of(small);
  set_roots(z_big, z_small, 2);
  // The slit at eigenvalue e's depth runs along the other eigenvalue's eigenvector.
  Line slit_big = SlitAt(glc, bundle, z_big, v_small);
  Line slit_small = SlitAt(glc, bundle, z_small, v_big);
  if (z_big <= z_small) {
    result.slits = {slit_big, slit_small};
  } else {
    result.slits = {slit_small, slit_big};
  }
  return result;
}

Classification Classify(const Glc& glc) {
  std::optional<Classification> result = TryClassify(glc);
  if (!result) {
    for (const auto& r : glc.rays) {
      if (!r.allFinite()) throw InputError("generator ray has non-finite coordinates");
    }
    throw InputError(
        "generators are collinear in ray space (they define a 1-parameter family of "
        "rays, not a GLC)");
  }
  return *std::move(result);
}

}  // namespace rayspace::glc

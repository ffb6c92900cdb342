// Random GLCs of a requested type, built from the affine direction field M of
// DESIGN.md ((s-u, t-v) = M (u,v) + b: the type is the eigenstructure of M) or, for
// EPI, from a plane of rays. Independent of the determinant formulas under test.
#pragma once

#include <random>

#include "tests/glc/glc_test_util.h"

namespace rayspace::glc::testing {

// Integer-exact configurations: integer M (V unimodular), integer b and uv.
// Otherwise random reals of moderate size.
inline Glc RandomGlc(GlcType type, std::mt19937_64& rng, bool integer) {
  std::uniform_int_distribution<int> small_int(-2, 2);
  std::uniform_int_distribution<int> nonzero_int(1, 3);
  std::uniform_real_distribution<double> real(-1.0, 1.0);
  std::bernoulli_distribution coin;
  auto value = [&](double lo_magnitude) {  // non-zero, |x| in [lo, ~2]
    if (integer) return double(nonzero_int(rng) * (coin(rng) ? 1 : -1));
    const double x = lo_magnitude + (2.0 - lo_magnitude) * std::abs(real(rng));
    return coin(rng) ? x : -x;
  };
  auto entry = [&] { return integer ? double(small_int(rng)) : 2.0 * real(rng); };

  Eigen::Matrix2d v, v_inverse;
  if (integer) {
    Eigen::Matrix2d shear_x, shear_y;
    shear_x << 1, small_int(rng), 0, 1;
    shear_y << 1, 0, small_int(rng), 1;
    v = shear_x * shear_y;
  } else {
    do {
      v << real(rng), real(rng), real(rng), real(rng);
    } while (std::abs(v.determinant()) < 0.2);
  }
  v_inverse = v.inverse();
  if (integer) v_inverse = v_inverse.array().round().matrix();

  std::array<Eigen::Vector2d, 3> uv;
  do {
    for (auto& p : uv) {
      p = integer ? Eigen::Vector2d(3 * small_int(rng), 3 * small_int(rng) + small_int(rng))
                  : Eigen::Vector2d(3 * real(rng), 3 * real(rng));
    }
  } while (std::abs((uv[1] - uv[0]).x() * (uv[2] - uv[0]).y() -
                    (uv[1] - uv[0]).y() * (uv[2] - uv[0]).x()) < (integer ? 0.5 : 1.0));
  const Eigen::Vector2d b(entry(), entry());

  Eigen::Matrix2d j = Eigen::Matrix2d::Zero();
  switch (type) {
    case GlcType::kPinhole: {
      const double mu = value(0.3);
      j << mu, 0, 0, mu;
      break;
    }
    case GlcType::kOrthographic:
      break;
    case GlcType::kPushbroom:
      j << 0, 0, 0, value(0.3);
      break;
    case GlcType::kXslit: {
      const double mu1 = value(0.3);
      double mu2;
      do {
        mu2 = value(0.3);
      } while (std::abs(mu2 - mu1) < 0.3);
      j << mu1, 0, 0, mu2;
      break;
    }
    case GlcType::kPencil: {
      const double mu = value(0.3);
      j << mu, value(0.3), 0, mu;
      break;
    }
    case GlcType::kTwistedOrthographic:
      j << 0, value(0.3), 0, 0;
      break;
    case GlcType::kBilinear: {
      const double alpha = integer ? double(small_int(rng)) : real(rng);
      const double beta = value(0.3);
      j << alpha, -beta, beta, alpha;
      break;
    }
    case GlcType::kEpi: {
      // All rays in the plane y = alpha x + gamma z + beta.
      const double alpha = entry(), gamma = entry(), beta = entry();
      // Each line is given by its x at z=0 (u) and z=1 (s); the three (u, s) must not
      // be collinear or the rays form only a 1-parameter family.
      std::array<Eigen::Vector2d, 3> us;
      do {
        for (auto& p : us) {
          p = integer ? Eigen::Vector2d(small_int(rng) * 2 + small_int(rng), small_int(rng))
                      : Eigen::Vector2d(3 * real(rng), 3 * real(rng));
        }
      } while (std::abs((us[1] - us[0]).x() * (us[2] - us[0]).y() -
                        (us[1] - us[0]).y() * (us[2] - us[0]).x()) < (integer ? 0.5 : 1.0));
      Glc glc;
      for (int i = 0; i < 3; ++i) {
        const double u = us[i].x(), s = us[i].y();
        glc.rays[i] << s, alpha * s + gamma + beta, u, alpha * u + beta;
      }
      return glc;
    }
  }
  const Eigen::Matrix2d m = v * j * v_inverse;
  return GlcFromField(m, b, uv);
}

}  // namespace rayspace::glc::testing

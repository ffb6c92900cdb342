#include "glc/glc.h"

#include <algorithm>
#include <cmath>

namespace rayspace::glc {
namespace {

// det[x y 1] over the three generators for columns x, y of (s,t,u,v).
double Det3(const Glc& glc, int x, int y) {
  const auto& r = glc.rays;
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) m.row(i) << r[i](x), r[i](y), 1.0;
  return m.determinant();
}

}  // namespace

Eigen::Vector4d RayAt(const Glc& glc, double a, double b) {
  return a * glc.rays[0] + b * glc.rays[1] + (1.0 - a - b) * glc.rays[2];
}

CharacteristicCoefficients CharacteristicEquation(const Glc& glc) {
  // Columns: s=0, t=1, u=2, v=3. A uses (s-u, t-v).
  Eigen::Matrix3d slope;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector4d& r = glc.rays[i];
    slope.row(i) << r(0) - r(2), r(1) - r(3), 1.0;
  }
  CharacteristicCoefficients k;
  k.a = slope.determinant();
  k.c = Det3(glc, 2, 3);
  k.b = Det3(glc, 0, 3) - Det3(glc, 1, 2) - 2.0 * k.c;
  return k;
}

double EdgeParallelResidual(const Glc& glc) {
  double worst = 0.0;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const Eigen::Vector4d d = glc.rays[i] - glc.rays[j];
    const Eigen::Vector2d st = d.head<2>();
    const Eigen::Vector2d uv = d.tail<2>();
    const double scale = st.norm() * uv.norm();
    if (scale == 0.0) continue;
    const double cross = st.x() * uv.y() - st.y() * uv.x();
    worst = std::max(worst, std::abs(cross) / scale);
  }
  return worst;
}

}  // namespace rayspace::glc

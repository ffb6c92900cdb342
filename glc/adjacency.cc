#include "glc/adjacency.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace rayspace::glc {
namespace {

// Table 2 of the paper, rows and columns in GlcType order (P, O, PB, X, PN, T, B),
// extended with EPI (last row and column; see adjacency.h for the argument).
constexpr std::array<std::array<bool, 8>, 8> kMayShareEdge = {{
    //  P      O      PB     X      PN     T      B      EPI
    {false, false, true, true, true, false, false, true},   // pinhole
    {false, false, true, false, false, true, false, true},  // orthographic
    {true, true, true, true, true, true, true, true},       // pushbroom
    {true, false, true, true, true, true, true, true},      // xslit
    {true, false, true, true, true, true, true, true},      // pencil
    {false, true, true, true, true, true, true, true},      // twisted orthographic
    {false, false, true, true, true, true, true, false},    // bilinear
    {true, true, true, true, true, true, false, false},     // epi
}};

}  // namespace

bool MayShareEdge(GlcType a, GlcType b) {
  return kMayShareEdge[static_cast<size_t>(a)][static_cast<size_t>(b)];
}

RayPairRelation Relation(const Eigen::Vector4d& r1, const Eigen::Vector4d& r2) {
  const Eigen::Vector2d slope1 = r1.head<2>() - r1.tail<2>();
  const Eigen::Vector2d slope2 = r2.head<2>() - r2.tail<2>();
  const Eigen::Vector2d dx = r2.tail<2>() - r1.tail<2>();
  const Eigen::Vector2d ds = slope2 - slope1;
  const double slope_scale =
      1.0 + std::max(slope1.cwiseAbs().maxCoeff(), slope2.cwiseAbs().maxCoeff());
  const double position_scale =
      std::max(r1.tail<2>().cwiseAbs().maxCoeff(), r2.tail<2>().cwiseAbs().maxCoeff());
  if (ds.norm() <= kClassifyTolerance * slope_scale) {
    return dx.norm() <= kClassifyTolerance * position_scale ? RayPairRelation::kIdentical
                                                            : RayPairRelation::kParallel;
  }
  // The rays meet iff the uv offset is parallel to the slope offset.
  const double cross = dx.x() * ds.y() - dx.y() * ds.x();
  return std::abs(cross) <= kClassifyTolerance * dx.norm() * ds.norm()
             ? RayPairRelation::kIntersecting
             : RayPairRelation::kSkew;
}

}  // namespace rayspace::glc

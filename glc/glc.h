// A General Linear Camera (paper section 3, Figure 2): the affine combinations
// r = a r1 + b r2 + (1-a-b) r3 of three generator rays in one 2PP.
#pragma once

#include <array>

#include <Eigen/Core>

#include "glc/ray.h"

namespace rayspace::glc {

struct Glc {
  TwoPlaneFrame frame;
  std::array<Eigen::Vector4d, 3> rays;  // generators, (s,t,u,v) in `frame`
};

// a r1 + b r2 + (1-a-b) r3, in (s,t,u,v) of glc.frame.
Eigen::Vector4d RayAt(const Glc& glc, double a, double b);

// The coefficients of the characteristic equation A l^2 + B l + C = 0 (paper eq. 1-3),
// computed literally from the generators' (s,t,u,v). l is a depth in frame
// coordinates (uv plane l=0, st plane l=1): the uv triangle swept to depth l is
// degenerate exactly at the roots. A = det[s-u t-v 1], C = det[u v 1],
// B = det[s v 1] - det[t u 1] - 2 C. These raw numbers depend on the frame, the
// plane positions and the units; Classify decides on normalised versions.
struct CharacteristicCoefficients {
  double a = 0, b = 0, c = 0;
};
CharacteristicCoefficients CharacteristicEquation(const Glc& glc);

// The edge-parallel condition (paper eq. 4): every edge of the s-t triangle is
// parallel to the corresponding edge of the u-v triangle. Returned as the largest
// |sin| of the angle between corresponding edges (0 = exactly parallel); an edge of
// zero length in either triangle counts as parallel.
double EdgeParallelResidual(const Glc& glc);

}  // namespace rayspace::glc

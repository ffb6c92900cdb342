// Table 2 of the paper: which GLC types may share an edge (two generator rays).
//
// Argument (checked constructively in tests/glc/adjacency_test.cc): two rays are
// parallel, intersecting or skew. Writing a GLC as the affine direction field
// d = M x + b (DESIGN.md), a shared edge fixes M on one direction e (M e = g, the
// slope difference of the two rays); the third ray chooses M on the other. Parallel
// rays (g = 0) allow orthographic, pushbroom, twisted orthographic (and EPI);
// intersecting rays (g parallel to e) allow pinhole, pushbroom, xslit, pencil (and
// EPI); skew rays allow pushbroom, xslit, pencil, twisted orthographic, bilinear.
// Two types may be adjacent when one relation allows both; a pinhole,
// orthographic or EPI camera is fixed by two of its rays, so two different cameras
// of one of those types never share an edge.
#pragma once

#include "glc/classify.h"

namespace rayspace::glc {

// Table 2 (the paper's 7 types), extended to EPI by the same argument: EPI may
// share an edge with every type whose rays can be coplanar (all but bilinear), and
// not with a different EPI. Symmetric.
bool MayShareEdge(GlcType a, GlcType b);

// How two rays of one GLC relate in space (the argument above).
enum class RayPairRelation { kParallel, kIntersecting, kSkew, kIdentical };
// Decided relative to the rays' separation and the tolerance kClassifyTolerance.
// Frame-independent: rays (s,t,u,v) of one 2PP are parallel when their slopes
// (s-u, t-v) agree, and intersect when the uv difference is parallel to the slope
// difference (they meet at depth -|duv|/|dslope| along it).
RayPairRelation Relation(const Eigen::Vector4d& r1, const Eigen::Vector4d& r2);

}  // namespace rayspace::glc

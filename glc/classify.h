// Classification of a GLC into the 8 types of Table 1 (paper eq. 1-4), with the
// singular geometry (centre, slits, direction) in world coordinates.
//
// Method. The type depends only on the three generator lines and the planes'
// normal (not on where the planes sit or how far apart they are). Classify
//  1. writes every generator as a position x_i at frame depth 0 and a slope
//     d_i = (s-u, t-v), and works with their differences in an orthonormal basis of
//     the generators' sum-zero space (so permutations change nothing), which also
//     removes the mean position and mean slope (a translation and a shear of
//     space; both preserve every type);
//  2. slopes all equal (spread below tolerance relative to 1 + |slope|):
//     orthographic;
//  3. moves to the "waist", the depth where the generator triangle is smallest;
//     a waist below tolerance relative to the uv triangle: all rays share a point,
//     pinhole (the centre is the waist);
//  4. scales positions by the waist size and slopes by their spread, so that every
//     number is O(1); rejects collinear generators; detects EPI (a common left null
//     vector: all rays in one plane, the triangle a segment at every depth);
//  5. picks a nearby depth with the best-conditioned triangle and forms the affine
//     direction field (d - mean d) = M (x - mean x) of DESIGN.md there. The
//     characteristic equation (eq. 1-3) is then C det(I + l M) = C (det(M) l^2 +
//     tr(M) l + 1), so the type is the eigenstructure of M (Table 1):
//       distinct real eigenvalues: xslit (both != 0) or pushbroom (one = 0, A = 0);
//       one defective double eigenvalue: pencil (!= 0) or twisted orthographic (0);
//       complex eigenvalues: bilinear;
//     and M = m I (edge-parallel, eq. 4) would be pinhole / orthographic, already
//     caught by steps 2-3.
// Every "= 0" is decided against kClassifyTolerance in these normalised units plus
// the rounding level of the input coordinates, and the value and tolerance of each
// decision are reported. The roots are the depths where the swept triangle
// degenerates; the slits lie at those depths, parallel to the planes.
#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "glc/glc.h"

namespace rayspace::glc {

enum class GlcType {
  kPinhole,
  kOrthographic,
  kPushbroom,
  kXslit,
  kPencil,
  kTwistedOrthographic,
  kBilinear,
  kEpi
};
inline constexpr std::array<GlcType, 8> kAllGlcTypes = {
    GlcType::kPinhole, GlcType::kOrthographic,        GlcType::kPushbroom, GlcType::kXslit,
    GlcType::kPencil,  GlcType::kTwistedOrthographic, GlcType::kBilinear,  GlcType::kEpi};

// "pinhole", "orthographic", "pushbroom", "xslit", "pencil",
// "twisted_orthographic", "bilinear", "epi".
std::string_view ToString(GlcType type);
// Inverse of ToString; none for an unknown name.
std::optional<GlcType> GlcTypeFromString(std::string_view name);

// Relative tolerance of every "= 0" decision, in the normalised units described
// above (slopes relative to their spread, positions relative to the data's size).
// Reason: a million times the rounding of doubles, so that configurations that are
// exactly degenerate before a rigid motion or a scaling by 1e-6..1e6 stay so after
// it, while a relative perturbation of 1e-7 is seen.
inline constexpr double kClassifyTolerance = 1e-9;

// One "= 0" decision: |value| <= tolerance means "zero".
struct Decision {
  double value = 0;      // the normalised quantity tested against zero
  double tolerance = 0;  // the threshold used
  bool IsZero() const { return !(std::abs(value) > tolerance); }
  // |value| / tolerance: <= 1 decided zero; the further from 1, the clearer.
  double Margin() const { return tolerance > 0 ? std::abs(value) / tolerance : 0.0; }
};

struct Line {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();       // world
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  // world, unit
};

struct Classification {
  GlcType type = GlcType::kEpi;

  // Normalised characteristic equation a t^2 + b t + c = 0 with c = 1 (a = det M,
  // b = tr M in normalised units, t = normalised depth from the reference depth);
  // zero for EPI and orthographic without a regular triangle.
  double a = 0, b = 0, c = 0;
  double discriminant = 0;  // b^2 - 4ac

  // Real roots of the characteristic equation as depths in glc.frame coordinates
  // (uv plane 0, st plane 1), ascending: 2 for xslit, 1 for pushbroom, pencil and
  // pinhole (the double root), 0 otherwise.
  int root_count = 0;
  std::array<double, 2> roots = {0, 0};

  // The decisions, in the order they are made (later ones are meaningful only when
  // reached; unreached ones keep value = tolerance = 0).
  Decision direction_spread;  // slope spread / (1 + |slope|) = 0 -> orthographic
  Decision waist;             // smallest triangle / uv triangle = 0 -> rays share a
                              // point -> pinhole
  Decision collinear;         // generators collinear in ray space -> no GLC
  Decision singular_pencil;   // triangle degenerate at every depth -> EPI
  Decision edge_parallel;     // traceless part of M = 0 (eq. 4, after the waist test)
  Decision double_root;       // eigenvalue discriminant of M = 0 (discriminant = 0)
  Decision zero_root;         // an eigenvalue of M = 0 (A = 0: a root at infinity);
                              // for a double root its square (sqrt sensitivity)

  std::optional<Eigen::Vector3d> center;     // pinhole, world
  std::optional<Eigen::Vector3d> direction;  // orthographic, world, unit
  std::vector<Line> slits;                   // 2 xslit, 1 pushbroom / pencil, world
};

// The decisions with their names ("direction_spread", "waist", "collinear",
// "singular_pencil", "edge_parallel", "double_root", "zero_root"), in the order
// they are made.
struct NamedDecision {
  std::string_view name;
  const Decision* decision = nullptr;
};
std::array<NamedDecision, 7> NamedDecisions(const Classification& classification);

// How clearly the type was decided: over the decisions that were reached, the
// smallest factor by which a value clears its threshold, Margin() for a decision
// taken as non-zero and 1 / Margin() for one taken as zero (infinite for an exact
// zero). Always >= 1; near 1 the GLC sits on a type boundary (a change of the
// order of the tolerance would change its type), and `decision` names the
// boundary: e.g. "double_root" between xslit and pencil, "zero_root" between
// xslit and pushbroom, "waist" between pinhole and the rest.
struct TypeMargin {
  double margin = std::numeric_limits<double>::infinity();
  std::string_view decision;  // empty when no decision was reached
};
TypeMargin ClassificationMargin(const Classification& classification);

// Classifies; none when the generators define no GLC: their (s,t,u,v) are
// collinear or coincide in ray space (within the tolerance), or a number is not
// finite. Cheap: fixed-size arithmetic, the only allocation is `slits`.
std::optional<Classification> TryClassify(const Glc& glc);
// As TryClassify; throws InputError("generators are collinear in ray space ...")
// when the generators define no GLC.
Classification Classify(const Glc& glc);

}  // namespace rayspace::glc

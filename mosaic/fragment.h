// Fragments resolved against a sequence: a GLC image whose ray at any fragment
// pixel can be evaluated, its crop polygon and its placement (paper sec. 4.2).
//
// Ray of a fragment at fragment pixel p:
//  - kView (pinhole GLC): calib::PixelToRay(camera, p), exactly (distortion
//    included); in the mosaic frame, ToTwoPlane of it.
//  - kGlc: three generator rays g_1..g_3 at fragment pixels p_1..p_3 (not
//    collinear); (a, b, 1-a-b) = barycentric coordinates of p in the triangle
//    p_1 p_2 p_3 (extrapolated outside it); the ray is
//    a G_1 + b G_2 + (1-a-b) G_3 with G_i = ToTwoPlane(frame, g_i): a true GLC in
//    the mosaic frame (glc::RayAt).
//  - kPushbroom from a flight segment: C0, C1 = centres of from_view and to_view,
//    d0 = from_view's optical axis, across = normalize(d0 x (C1 - C0)), f =
//    focal_px. Fragment pixel (x, y) of a W x H fragment sees the ray with
//    origin C0 + x/(W-1) (C1 - C0) and direction d0 + (y - (H-1)/2)/f * across:
//    a fixed across-track fan sliding along the flight line (all rays meet the
//    flight line and are parallel to the plane spanned by d0 and `across`). It
//    is built as a kGlc with generators at pixels (0,0), (W-1,0), (0,H-1).
//  - kXslit: slit 1 = the flight line C0 C1; slit 2 = the line through
//    Q = (C0+C1)/2 + D d0 (D = second_slit_distance, metres, may be negative =
//    above the cameras) along `across`. Pixel (x, y) sees the ray from
//    P1 = C0 + x/(W-1) (C1 - C0) through P2 = Q + (y - (H-1)/2)/f |D| across,
//    directed along sign(D) (P2 - P1) so that it looks the way d0 does. As |D| grows
//    it tends to the pushbroom. Built as a kGlc like the pushbroom.
//  Both are exact GLCs when the frame's planes are parallel to the slits (a
//  level flight line and a nadir-ish frame normal); otherwise they are the GLC
//  spanned by the three generators, which is still a valid fragment.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/camera.h"
#include "calib/sequence.h"
#include "glc/ray.h"
#include "mosaic/layout.h"
#include "mosaic/polygon.h"

namespace rayspace::mosaic {

struct Fragment {
  std::string name;
  FragmentKind kind = FragmentKind::kView;  // kPushbroom/kXslit are resolved to generators
  int view_index = -1;                      // kView: index into the sequence's views
  calib::Camera camera;                     // kView, kCamera (view_index -1: a virtual camera)
  std::array<GlcGenerator, 3> generators;   // every other kind
  int width = 0, height = 0;                // fragment pixels
  std::vector<Eigen::Vector2d> crop;        // closed polygon in fragment pixels (>= 3 points)
  Eigen::Affine2d output_from_fragment = Eigen::Affine2d::Identity();
  // kPushbroom/kXslit: the world rays of the formulas above at the crop's corners
  // and centroid (symmetric, unlike the generators; used to choose the frame).
  std::vector<glc::Ray> representative;
};

// Resolves `spec` (fragment `index` of `layout`) against the sequence: view ids to
// indices, pushbroom/xslit to generators, an empty crop to the fragment
// rectangle [-0.5, w-0.5] x [-0.5, h-0.5]. Throws InputError naming
// "<layout.where>: fragments[i].field" (unknown view, from_view == to_view, zero
// second slit distance, collinear generator pixels, crop outside the fragment).
Fragment ResolveFragment(const Layout& layout, size_t index, const calib::Sequence& sequence);

// A few world rays that represent the fragment (for choosing the mosaic frame):
// the rays at the crop polygon's corners and its centroid.
std::vector<glc::Ray> RepresentativeRays(const Fragment& fragment);

// Evaluates a fragment's rays in a given mosaic frame.
class FragmentRays {
 public:
  // Throws InputError naming `where` if a generator ray is (nearly) parallel to
  // the frame's planes.
  FragmentRays(const Fragment& fragment, const glc::TwoPlaneFrame& frame, std::string where);
  // (s,t,u,v) of the ray at fragment pixel p; none if it is (nearly) parallel
  // to the planes (only possible for kView).
  std::optional<Eigen::Vector4d> At(const Eigen::Vector2d& fragment_pixel) const;

 private:
  const Fragment* fragment_;
  glc::TwoPlaneFrame frame_;
  Eigen::Matrix<double, 4, 3> glc_map_;  // kGlc: stuv = M (x, y, 1)
};

}  // namespace rayspace::mosaic

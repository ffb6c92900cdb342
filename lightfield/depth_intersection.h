// Internal to lightfield/ (not installed, not for other modules): a ray against one
// view's depth map, the depth-map proxy of light_field.h (steps 2 and 4).
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "glc/ray.h"
#include "lightfield/image_cache.h"
#include "lightfield/view_geometry.h"

namespace rayspace::lightfield {

// The first intersection of `ray` (t in [t_min, t_max]) with the surface that the
// view `g` sees in its depth map `depth` (a depth block of the view): the part of
// the ray in front of the camera and within the view's depth range (widened by
// 1%) is projected into the view and marched at <= 1 pixel steps, comparing the
// ray's z along the optical axis with SurfaceDepth; the first crossing from in
// front of the surface is refined by bisection. A crossing whose residual exceeds
// 1% of z (a discontinuity "curtain") is not a surface the view sees: the march
// goes on to the next crossing after the ray is in front again. On a hit inside
// the image, *t_hit is the ray parameter and *pixel_hit the view's pixel; false if
// there is none (or the depth map has no surface at all).
bool IntersectDepth(const glc::Ray& ray, const ViewGeometry& g, const Block& depth, double t_min,
                    double t_max, double* t_hit, Eigen::Vector2d* pixel_hit);

// Steps of IntersectDepth's march along the image segment pa -> pb: one per
// pixel of its length plus one, within [2, 8192] (8192 for a NaN length).
int MarchSteps(const Eigen::Vector2d& pa, const Eigen::Vector2d& pb);

// Depth of the view's surface at pixel (x, y): bilinear inside a continuous cell
// with 4 valid samples (within 3% of the nearest: kDiscontinuity in the .cc),
// nearest sample otherwise; +inf where there is no surface
// (0 = miss) or outside the image.
float SurfaceDepth(const Block& b, double x, double y);

// *depth = SurfaceDepth(b, x, y); true if |SurfaceDepth(b, x1, y1) - *depth| <=
// tolerance *depth (in double). Where the two points are within 1e-5 pixels and
// SurfaceDepth reads them from the same taps, the answer is known without the
// second: the same tap (the same bits), or an interpolating cell (within 2e-6 of
// each other, for a tolerance of at least that).
bool SurfaceDepthsClose(const Block& b, double x, double y, double x1, double y1, double tolerance,
                        float* depth);

// The cells of row y (taps y, y + 1) that SurfaceDepth interpolates to a finite
// depth: bit x - x0 set, for x in [x0, x1] (at most 64 cells; taps x1 + 1 and
// y + 1 in the map), where the cell of taps (x, y) .. (x + 1, y + 1) has its
// four depths in (0, FLT_MAX / 4] and within 3% of the nearest (kDiscontinuity,
// the same float operations as SurfaceDepth). Two points within 1e-5 pixels
// that SurfaceDepth reads from one such cell are SurfaceDepthsClose for any
// tolerance of at least 2e-6 (its first case), without reading the map.
uint64_t InterpolatedCells(const Block& b, int y, int x0, int x1);

// True if the depth map has no surface (0) at the four pixels that bilinear
// sampling at (x, y) reads (BilinearRgb8's clamped taps) and at the pixels next
// to them: a 4 x 4 window, clipped to the image.
bool NothingAround(const Block& b, double x, double y);

}  // namespace rayspace::lightfield

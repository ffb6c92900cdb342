// The layout map of a ray mesh (paper Figure 10): GLC types as colours.
#pragma once

#include <opencv2/core.hpp>

#include "glc/classify.h"
#include "mosaic/tiling_check.h"

namespace rayspace::mosaic {

struct RayMesh;  // mosaic/ray_mesh.h

// RGB colour of a type on the layout map (8-bit): pinhole blue (0,0,255),
// xslit red (255,0,0), pushbroom green (0,200,0) as in Figure 10; orthographic
// cyan, pencil orange, twisted orthographic magenta, bilinear yellow, epi grey.
cv::Vec3b LayoutColor(glc::GlcType type);

// The layout map: a CV_8UC4 RGBA image of the mesh's output size, each covered
// triangle filled with its type's colour (alpha 255), uncovered pixels black and
// transparent (alpha 0), violations marked with white circles, and a legend
// (colour swatch + type name + triangle count, for every type present) drawn in
// the top-left corner on an opaque dark background. Triangle edges are not drawn
// here (solid colours; DrawLayoutOverlay draws the mesh). Deterministic.
// With kMargin each classified triangle is coloured instead by how clearly its
// type was decided (TilingReport::margins, MarginColor) and the legend shows that
// scale.
enum class LayoutMapColours { kType, kMargin };
cv::Mat DrawLayoutMap(const RayMesh& mesh, const TilingReport& report,
                      LayoutMapColours colours = LayoutMapColours::kType);

// The layout overlay: where each GLC sits on the rendered picture. `rendered` is
// the render as CV_8UC3 RGB of the mesh's output size; the overlay (CV_8UC3 RGB)
// shows it faded (grey, halfway to white), each covered triangle tinted with its
// colour (type or margin, as DrawLayoutMap) at 30 % and outlined with it, the
// violation rings and the legend. Deterministic.
cv::Mat DrawLayoutOverlay(const RayMesh& mesh, const TilingReport& report, const cv::Mat& rendered,
                          LayoutMapColours colours = LayoutMapColours::kType);

// Colour of a classification margin: red at 1 (on a type boundary) through
// yellow (1e3) to green (>= 1e6 and infinity), linear in log10(margin).
inline constexpr int kMarginMapDecades = 6;
cv::Vec3b MarginColor(double margin);

}  // namespace rayspace::mosaic

#include "mosaic/layout.h"

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "base/error.h"
#include "base/limits.h"
#include "calib/sequence.h"
#include "mosaic/fragment.h"

namespace rayspace::mosaic {

std::string_view ToString(FragmentKind kind) {
  switch (kind) {
    case FragmentKind::kView:
      return "view";
    case FragmentKind::kPushbroom:
      return "pushbroom";
    case FragmentKind::kXslit:
      return "xslit";
    case FragmentKind::kGlc:
      return "glc";
    case FragmentKind::kCamera:
      return "camera";
  }
  return "?";
}

std::string_view ToString(ProxyChoice proxy) {
  switch (proxy) {
    case ProxyChoice::kAuto:
      return "auto";
    case ProxyChoice::kDepthMaps:
      return "depth_maps";
    case ProxyChoice::kPlane:
      return "plane";
  }
  return "?";
}

Eigen::Affine2d MakePlacement(const Eigen::Vector2d& translate, double rotate_deg,
                              const Eigen::Vector2d& scale) {
  Eigen::Affine2d placement = Eigen::Affine2d::Identity();
  placement.translate(translate);
  placement.rotate(rotate_deg * std::numbers::pi / 180.0);
  placement.scale(scale);
  return placement;
}

void ValidateLayout(const Layout& layout) {
  const std::string top = layout.where + ": ";
  if (layout.width < 1 || layout.height < 1) {
    throw InputError(top + "output: width and height must be at least 1, got " +
                     std::to_string(layout.width) + " x " + std::to_string(layout.height));
  }
  limits::CheckOutputSize(layout.width, layout.height, top + "output");
  // The finest cell the mesh is built with.
  int cell_px = layout.cell_px;
  std::string cell_field = "mesh.cell_px";
  if (const auto& adaptive = layout.adaptive_cells) {
    cell_px = adaptive->min_px;
    cell_field = "mesh.min_px";
    if (adaptive->max_px < adaptive->min_px) {
      throw InputError(top + "mesh.max_px: must be at least mesh.min_px (" +
                       std::to_string(adaptive->min_px) + "), got " +
                       std::to_string(adaptive->max_px));
    }
    if (!(std::isfinite(adaptive->tolerance_px) && adaptive->tolerance_px > 0)) {
      throw InputError(top + "mesh.tolerance_px: must be a positive number of pixels");
    }
  }
  if (cell_px < 1) {
    throw InputError(top + cell_field + ": must be at least 1, got " + std::to_string(cell_px));
  }
  // The ray mesh holds a vertex per cell corner (and indexes them with int).
  const int64_t cells = ((int64_t{layout.width} + cell_px - 1) / cell_px) *
                        ((int64_t{layout.height} + cell_px - 1) / cell_px);
  if (cells > limits::kMaxMeshCells) {
    throw InputError(top + cell_field + ": " + std::to_string(cell_px) + " gives " +
                     std::to_string(cells) + " mesh cells for the " + std::to_string(layout.width) +
                     " x " + std::to_string(layout.height) + " output, more than " +
                     std::to_string(limits::kMaxMeshCells) + "; use larger cells");
  }
  if (layout.supersampling < 1 || layout.supersampling > 16) {
    throw InputError(top + "supersampling: must be in 1..16, got " +
                     std::to_string(layout.supersampling));
  }
  if (layout.sampling_planes && layout.radiance.model) {
    throw InputError(top + "sampling_planes: fitted to a sequence's depth; the layout ray traces " +
                     layout.radiance.model->Field());
  }
  if (layout.sampling_planes && !layout.frames.empty()) {
    throw InputError(top + "sampling_planes: not available for a layout over several frames " +
                     "(\"frames\")");
  }
  if (layout.radiance.views < 1) {
    throw InputError(top + "radiance.views: must be at least 1, got " +
                     std::to_string(layout.radiance.views));
  }
  if (const auto& plane = layout.radiance.plane) {
    if (!plane->point.allFinite() || !plane->normal.allFinite()) {
      throw InputError(top + "radiance.plane: non-finite number");
    }
    if (!(plane->normal.norm() > 1e-12))
      throw InputError(top + "radiance.plane.normal: zero vector");
  }
  if (!(layout.uncovered_rgb.minCoeff() >= 0 && layout.uncovered_rgb.maxCoeff() <= 1)) {
    throw InputError(top + "uncovered: colour components must be in [0, 1]");
  }
  auto check_frame = [&](const FrameSpec& frame, const std::string& w) {
    if (!frame.origin.allFinite() || !frame.normal.allFinite() || !std::isfinite(frame.spacing)) {
      throw InputError(w + ": non-finite number");
    }
    if (frame.normal.norm() < 1e-12) throw InputError(w + ".normal: zero vector");
    if (!(frame.spacing > 0)) throw InputError(w + ".spacing: must be > 0");
  };
  if (layout.frame) check_frame(*layout.frame, top + "frame");
  if (layout.frame && !layout.frames.empty()) {
    throw InputError(top + "frames: give either \"frame\" or \"frames\", not both");
  }
  for (size_t i = 0; i < layout.frames.size(); ++i) {
    const ColumnFrameSpec& spec = layout.frames[i];
    const std::string w = top + "frames[" + std::to_string(i) + "]";
    check_frame(spec.frame, w);
    const double expected_begin = i == 0 ? -0.5 : layout.frames[i - 1].x_end;
    if (!(spec.x_begin == expected_begin)) {
      std::ostringstream message;
      message << w << ".x: must begin at " << expected_begin
              << (i == 0 ? " (the output's left edge)" : " (where the previous frame ends)")
              << ", got " << spec.x_begin;
      throw InputError(message.str());
    }
    if (!(spec.x_end > spec.x_begin)) throw InputError(w + ".x: must end after it begins");
    if (i + 1 == layout.frames.size() && !(spec.x_end == layout.width - 0.5)) {
      std::ostringstream message;
      message << w << ".x: the last frame must end at the output's right edge "
              << layout.width - 0.5 << ", got " << spec.x_end;
      throw InputError(message.str());
    }
  }
  if (layout.radiance.model) {
    const RadianceSpec::Model& model = *layout.radiance.model;
    if (!layout.sequence.empty()) {
      throw InputError(top + "sequence: a layout renders a sequence or " + model.Field() +
                       ", not both");
    }
    if (model.obj.empty() == model.builtin.empty()) {
      throw InputError(top + "radiance: give one of \"model\" (an OBJ file) or \"builtin\"");
    }
  }
  if (layout.fragments.empty()) throw InputError(top + "fragments: no fragments");
  for (size_t i = 0; i < layout.fragments.size(); ++i) {
    const FragmentSpec& f = layout.fragments[i];
    const std::string w = top + "fragments[" + std::to_string(i) + "]";
    const Eigen::Matrix<double, 2, 3> m = f.output_from_fragment.matrix().topRows<2>();
    if (!m.allFinite()) throw InputError(w + ".placement: non-finite number (NaN or inf)");
    const double det = m.leftCols<2>().determinant();
    const double scale2 = m.leftCols<2>().squaredNorm();
    // Singular: the map squashes the fragment to (nearly) a line.
    if (!(std::abs(det) > 1e-12 * std::max(scale2, 1e-300))) {
      throw InputError(w + ".placement: singular transform (determinant " + std::to_string(det) +
                       ")");
    }
    if (layout.radiance.model && NeedsSequence(f.kind)) {
      throw InputError(w + ".source." + std::string(ToString(f.kind)) +
                       ": needs a sequence; a layout that renders " +
                       layout.radiance.model->Field() + " takes glc or camera fragments");
    }
    if (f.kind == FragmentKind::kView && f.view.empty()) {
      throw InputError(w + ".source.view: empty view id");
    }
    if (f.kind == FragmentKind::kCamera) {
      calib::ValidateCamera(f.camera, w + ".source.camera");
    } else if (f.kind != FragmentKind::kView && (f.width < 2 || f.height < 2)) {
      throw InputError(w + ".source." + std::string(ToString(f.kind)) +
                       ".size: must be at least 2 x 2, got " + std::to_string(f.width) + " x " +
                       std::to_string(f.height));
    }
    if ((f.kind == FragmentKind::kPushbroom || f.kind == FragmentKind::kXslit) &&
        (!std::isfinite(f.focal_px) || f.focal_px < 0)) {
      throw InputError(w + ".source." + std::string(ToString(f.kind)) +
                       ".focal_px: must be > 0 (or 0 = from the view)");
    }
    if (f.kind == FragmentKind::kXslit &&
        !(std::isfinite(f.second_slit_distance) && f.second_slit_distance != 0)) {
      throw InputError(w + ".source.xslit.second_slit_distance: must be finite and non-zero");
    }
    if (f.kind == FragmentKind::kGlc) {
      for (size_t g = 0; g < 3; ++g) {
        const auto& gen = f.generators[g];
        const std::string gw = w + ".source.glc.generators[" + std::to_string(g) + "]";
        if (!gen.pixel.allFinite() || !gen.origin.allFinite() || !gen.direction.allFinite()) {
          throw InputError(gw + ": non-finite number");
        }
        if (gen.direction.norm() < 1e-12) throw InputError(gw + ".direction: zero vector");
      }
      const Eigen::Vector2d a = f.generators[1].pixel - f.generators[0].pixel;
      const Eigen::Vector2d b = f.generators[2].pixel - f.generators[0].pixel;
      if (std::abs(a.x() * b.y() - a.y() * b.x()) < 1e-9 * (a.squaredNorm() + b.squaredNorm()) ||
          a.squaredNorm() + b.squaredNorm() == 0) {
        throw InputError(w + ".source.glc.generators: the three pixels are collinear");
      }
    }
    if (!f.crop.empty()) {
      const std::string cw = w + ".crop";
      if (f.crop.size() < 3) {
        throw InputError(cw + ": a crop polygon needs at least 3 points, got " +
                         std::to_string(f.crop.size()));
      }
      for (const auto& p : f.crop) {
        if (!p.allFinite()) throw InputError(cw + ": non-finite point");
      }
      if (PolygonSelfIntersects(f.crop)) {
        throw InputError(cw + ": the polygon crosses itself");
      }
      if (std::abs(PolygonArea(f.crop)) < 1e-9)
        throw InputError(cw + ": the polygon has zero area");
    }
  }
}

}  // namespace rayspace::mosaic

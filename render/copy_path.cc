#include "render/copy_path.h"

namespace rayspace::render {

int64_t CountCopyTriangles(const mosaic::RayMesh& mesh) {
  int64_t count = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    if (mesh.vertices[tri[0]].covered && mesh.vertices[tri[1]].covered &&
        mesh.vertices[tri[2]].covered && mosaic::CopyFragment(mesh, static_cast<int>(t)) >= 0) {
      ++count;
    }
  }
  return count;
}

const PinnedViewImage* PinnedFragments::Get(const mosaic::RayMesh& mesh, const ViewSampler& sampler,
                                            int fragment) {
  const std::optional<PinnedViewImage>* pinned = nullptr;
  for (const auto& [f, held] : images_) {
    if (f == fragment) pinned = &held;
  }
  if (pinned == nullptr) {
    images_.emplace_back(fragment, sampler.PinViewImage(mesh.fragments[fragment].view_index));
    pinned = &images_.back().second;
  }
  return pinned->has_value() ? &**pinned : nullptr;
}

void CopyRow(const PinnedViewImage& image, const Eigen::Matrix<double, 2, 3>& source, double y,
             int x_begin, int x_end, const cv::Vec4f& outside, cv::Vec4f* out) {
  // The source pixel is affine in x along the row: sx = a x + bx, sy = c x + by.
  const double a = source(0, 0), c = source(1, 0);
  const double bx = source(0, 1) * y + source(0, 2), by = source(1, 1) * y + source(1, 2);
  const double x_max = image.width - 0.5, y_max = image.height - 0.5;
  for (int x = x_begin; x < x_end; ++x, ++out) {
    const double sx = a * x + bx, sy = c * x + by;
    if (!(sx >= -0.5 && sy >= -0.5 && sx <= x_max && sy <= y_max)) {
      *out = outside;
      continue;
    }
    const Eigen::Vector3f rgb = BilinearRgb8(image.rgb, image.width, image.height, sx, sy);
    *out = cv::Vec4f(rgb.x(), rgb.y(), rgb.z(), 1.0f);
  }
}

}  // namespace rayspace::render

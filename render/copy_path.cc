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

const PinnedViewImage* PinnedFragments::Get(const mosaic::RayMesh& mesh,
                                            const ViewSampler& sampler, int fragment) {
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

}  // namespace rayspace::render

// Internal to lightfield/ (not installed, not for other modules): the light field's
// decoded source images. Each view's colour image and depth map is decoded whole,
// once per residency, into a Block and held in an LRU of at most a byte budget; a
// block in use (pinned by a running call) is never evicted. See light_field.h,
// "Image memory".
#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "calib/sequence.h"
#include "render/mip_pyramid.h"
#include "render/source_image.h"
#include "scene/radiance.h"

namespace rayspace::lightfield {

// A decoded block: one view's colour (8-bit RGB, row-major) or depth (float).
struct Block {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  std::vector<float> depth;
  float depth_min = 0, depth_max = 0;  // over valid (> 0, finite) depths; 0,0 if none
  int64_t filled_pixels = 0;  // depth: unknown pixels filled at decode (ImageCache's fill_holes)
  size_t bytes = 0;  // of rgb or depth (mip levels, when built, add at most a third of rgb's)
  // Colour: the mip levels over `rgb`, built by the first sample that needs a
  // level >= 1 (LightFieldOptions::minification), shared by every thread.
  std::unique_ptr<render::MipPyramid> pyramid;
};
using BlockPtr = std::shared_ptr<const Block>;

// The kernel's colour at pixel (x, y) (clamped to the border pixels).
inline Eigen::Vector3f SourceRgb(const Block& b, scene::Interpolation kernel, double x, double y) {
  return render::SampleRgb8(kernel, b.rgb.data(), b.width, b.height, x, y);
}

// Per-call set of pinned blocks (few views per coherent batch: linear search).
struct Pinned {
  std::vector<std::pair<int, BlockPtr>> blocks;
};

// The LRU of decoded blocks of a sequence's views. A block's key is 2 * view + 0
// for its colour image, 2 * view + 1 for its depth map. Thread-safe.
//
// With `fill_holes`, the depth map of a view with a confidence map (estimated
// depth: 0 = unknown) has its unknown pixels filled when it is decoded, by
// depth::FillSmallHoles from the known depths around them (any hole size,
// between_known: closed between its rims, never extended past a surface's
// outline; the view's grey levels guide it along image edges). The file is not
// changed.
class ImageCache {
 public:
  // Keeps a reference to `sequence`, which must outlive the cache. budget_bytes > 0.
  ImageCache(const calib::Sequence& sequence, size_t budget_bytes, bool fill_holes = false);
  ImageCache(const ImageCache&) = delete;
  ImageCache& operator=(const ImageCache&) = delete;

  // The block, decoded if not resident (InputError naming the file and
  // "views[i].image" or "views[i].depth" if it cannot be read or its size is not
  // the camera's), marked most recently used. Blocks nobody else holds are
  // evicted, least recently used first, while the cache is over its budget.
  BlockPtr Acquire(int key) const;

  // The block, pinned in `pinned` for the rest of the call (Acquire on first use).
  const Block& Get(Pinned& pinned, int key) const {
    for (const auto& [k, b] : pinned.blocks) {
      if (k == key) return *b;
    }
    pinned.blocks.emplace_back(key, Acquire(key));
    return *pinned.blocks.back().second;
  }

  struct CacheStats {
    size_t resident_bytes = 0;        // decoded blocks held now
    size_t peak_resident_bytes = 0;   // maximum ever held
    int64_t loads = 0;                // blocks decoded (misses)
    int64_t hits = 0;                 // block requests served from the LRU
    int64_t filled_depth_pixels = 0;  // summed over the depth blocks decoded (fill_holes)
  };
  CacheStats Stats() const;

 private:
  // Decodes the block of `key` (not cached).
  BlockPtr Load(int key) const;

  const calib::Sequence& sequence_;
  size_t budget_bytes_;
  bool fill_holes_;
  mutable std::mutex mutex_;
  mutable std::list<int> lru_;  // front = most recent
  struct Entry {
    BlockPtr block;
    std::list<int>::iterator position;
  };
  mutable std::unordered_map<int, Entry> entries_;
  mutable std::vector<std::unique_ptr<std::mutex>> load_mutex_;  // per key
  mutable size_t resident_ = 0, peak_ = 0;
  mutable int64_t loads_ = 0, hits_ = 0, filled_ = 0;
};

}  // namespace rayspace::lightfield

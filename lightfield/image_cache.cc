#include "lightfield/image_cache.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <limits>
#include <string>

#include <opencv2/imgproc.hpp>

#include "base/error.h"
#include "depth/fill.h"
#include "io/image_io.h"

namespace rayspace::lightfield {

namespace {

// Fills the unknown (0) pixels of `depth` as the class comment says, guided by
// the grey levels of the view's colour block `colour` (its size); returns how
// many it filled.
int64_t FillHoles(const Block& colour, std::vector<float>& depth) {
  const int width = colour.width, height = colour.height;
  RAYSPACE_CHECK(depth.size() == static_cast<size_t>(width) * height);
  cv::Mat known(height, width, CV_32FC1, depth.data());  // (wraps `depth`)
  if (cv::countNonZero(known) == static_cast<int>(known.total())) return 0;
  const cv::Mat rgb(height, width, CV_8UC3, const_cast<uint8_t*>(colour.rgb.data()));
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  grey.convertTo(grey, CV_32F, 1.0 / 255);
  const cv::Mat none = cv::Mat::zeros(height, width, CV_32FC1);
  depth::FillOptions options;
  options.max_hole_share = 1;
  options.between_known = true;
  const depth::ConsistentDepth filled =
      depth::FillSmallHoles({known.clone(), none}, none, grey, options);
  const int64_t count = cv::countNonZero(filled.depth) - cv::countNonZero(known);
  filled.depth.copyTo(known);
  return count;
}

}  // namespace

ImageCache::ImageCache(const calib::Sequence& sequence, size_t budget_bytes, bool fill_holes)
    : sequence_(sequence), budget_bytes_(budget_bytes), fill_holes_(fill_holes) {
  for (size_t i = 0; i < 2 * sequence.views.size(); ++i) {
    load_mutex_.push_back(std::make_unique<std::mutex>());
  }
}

BlockPtr ImageCache::Load(int key) const {
  const int view = key / 2;
  const bool is_depth = key % 2 == 1;
  const calib::View& v = sequence_.views[view];
  const std::filesystem::path& path = is_depth ? *v.depth : v.image;
  const std::string field = "views[" + std::to_string(view) + "]." + (is_depth ? "depth" : "image");
  // Each load decodes the whole file through its own OIIO::ImageInput (io::ReadImage):
  // no cache object is shared between threads or outlives a LightField, and the
  // error names OpenImageIO's reason.
  cv::Mat image;
  try {
    image = io::ReadImage(path, is_depth ? io::PixelType::kFloat : io::PixelType::kUint8);
  } catch (const InputError& error) {
    throw InputError(std::string(error.what()) + " (" + field + ")");
  }
  if (image.cols != v.camera.width || image.rows != v.camera.height) {
    throw InputError(path.string() + ": image is " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + ", camera of " + field + " is " +
                     std::to_string(v.camera.width) + "x" + std::to_string(v.camera.height));
  }
  auto block = std::make_shared<Block>();
  block->width = image.cols;
  block->height = image.rows;
  const size_t pixels = static_cast<size_t>(image.cols) * image.rows;
  const int channels = image.channels();
  if (is_depth) {
    // The first channel is the depth; non-positive and non-finite values are unknown.
    block->depth.resize(pixels);
    const float* source = image.ptr<float>();
    float lo = std::numeric_limits<float>::infinity(), hi = 0;
    for (size_t i = 0; i < pixels; ++i) {
      float d = source[i * channels];
      if (!(d > 0) || !std::isfinite(d)) d = 0;
      block->depth[i] = d;
    }
    if (fill_holes_ && v.confidence) {
      // The view's colour block, through the cache (decoded once, needed by the
      // render anyway; its own loader, so no lock of this key is taken again).
      const BlockPtr colour = Acquire(2 * view);
      block->filled_pixels = FillHoles(*colour, block->depth);
    }
    for (float d : block->depth) {
      if (d == 0) continue;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    block->depth_min = hi > 0 ? lo : 0;
    block->depth_max = hi;
    block->bytes = pixels * sizeof(float);
  } else {
    // RGB from the first three channels; grey (or grey + alpha) is replicated.
    block->rgb.resize(pixels * 3);
    const uint8_t* source = image.ptr<uint8_t>();
    for (size_t i = 0; i < pixels; ++i) {
      for (int c = 0; c < 3; ++c) {
        block->rgb[3 * i + c] = source[i * channels + (channels >= 3 ? c : 0)];
      }
    }
    block->bytes = pixels * 3;
    block->pyramid =
        std::make_unique<render::MipPyramid>(block->rgb.data(), block->width, block->height);
  }
  return block;
}

BlockPtr ImageCache::Acquire(int key) const {
  // A resident block, marked most recently used; null if not resident.
  const auto find_resident = [&]() -> BlockPtr {
    std::lock_guard lock(mutex_);
    auto it = entries_.find(key);
    if (it == entries_.end()) return nullptr;
    lru_.splice(lru_.begin(), lru_, it->second.position);
    ++hits_;
    return it->second.block;
  };
  if (BlockPtr block = find_resident()) return block;
  // Decode outside the cache lock; one loader per key (check again under it:
  // another thread may have loaded the block meanwhile).
  std::lock_guard load_lock(*load_mutex_[key]);
  if (BlockPtr block = find_resident()) return block;
  BlockPtr block = Load(key);
  std::lock_guard lock(mutex_);
  ++loads_;
  filled_ += block->filled_pixels;
  lru_.push_front(key);
  entries_[key] = Entry{block, lru_.begin()};
  resident_ += block->bytes;
  // Evict least recently used blocks that nobody is using (use_count 1 = only
  // the cache holds it) until within budget.
  for (auto it = std::prev(lru_.end()); resident_ > budget_bytes_;) {
    const bool at_front = it == lru_.begin();
    auto entry = entries_.find(*it);
    auto previous = at_front ? it : std::prev(it);
    if (entry->second.block.use_count() == 1 && entry->second.block != block) {
      resident_ -= entry->second.block->bytes;
      entries_.erase(entry);
      lru_.erase(it);
    }
    if (at_front) break;
    it = previous;
  }
  peak_ = std::max(peak_, resident_);
  return block;
}

ImageCache::CacheStats ImageCache::Stats() const {
  std::lock_guard lock(mutex_);
  return {resident_, peak_, loads_, hits_, filled_};
}

}  // namespace rayspace::lightfield

// The largest inputs rayspace accepts, in one place (docs/limits.md lists them).
//
// Every reader checks sizes against these before it allocates, so a file or an
// option that claims a huge size is an InputError (exit 2), not an allocation
// failure or an out-of-memory kill. The numbers are far above any real sequence
// or layout and far below what would exhaust a machine's memory.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "base/error.h"

namespace rayspace::limits {

// Nesting of arrays/objects in a JSON file, and of sequences/maps in an OpenCV
// FileStorage (YAML, XML, JSON) file. Real files nest fewer than 10 levels.
inline constexpr int kMaxNestingDepth = 100;

// Width or height of any image read into memory (source views, depth maps,
// textures, masks), of a camera in a sequence, and of a synthetic view.
inline constexpr int64_t kMaxImageSide = 65536;
// Pixels of any one image held in memory at once: 2^28 (16384 x 16384).
inline constexpr int64_t kMaxImagePixels = int64_t{1} << 28;
// Channels of an image file (RGBA, or the 6 of a ray export).
inline constexpr int kMaxImageChannels = 16;

// Width or height of a rendered output (render, animate). Outputs are written in
// strips, so they may be larger than one in-memory image, up to kMaxOutputPixels.
inline constexpr int64_t kMaxOutputSide = 1 << 20;
inline constexpr int64_t kMaxOutputPixels = int64_t{1} << 32;

// Cells of a layout's ray mesh (output pixels / mesh.cell_px^2): about 200 bytes
// each, so 2^24 cells is a few GiB.
inline constexpr int64_t kMaxMeshCells = int64_t{1} << 24;

// Views in a sequence, frames of a camera path or an animation.
inline constexpr int64_t kMaxViews = 100000;
inline constexpr int64_t kMaxFrames = 100000;

// Bytes of a text input read whole (JSON, OBJ/MTL, COLMAP text, OpenCV YAML).
inline constexpr int64_t kMaxTextFileBytes = int64_t{1} << 30;

// Side of a plot panel (calib show --plot).
inline constexpr int kMaxPlotPanel = 8192;

// Throws InputError("<where>: must be in LO..HI, got VALUE") unless lo <= value <= hi.
inline void CheckRange(int64_t value, int64_t lo, int64_t hi, std::string_view where) {
  if (value < lo || value > hi) {
    throw InputError(std::string(where) + ": must be in " + std::to_string(lo) + ".." +
                     std::to_string(hi) + ", got " + std::to_string(value));
  }
}

// An image of width x height x channels that is to be held in memory.
inline void CheckImageSize(int64_t width, int64_t height, int64_t channels,
                           std::string_view where) {
  if (width < 1 || height < 1 || width > kMaxImageSide || height > kMaxImageSide ||
      width * height > kMaxImagePixels) {
    throw InputError(std::string(where) + ": image size " + std::to_string(width) + "x" +
                     std::to_string(height) + " outside the limits (1.." +
                     std::to_string(kMaxImageSide) + " per side, " +
                     std::to_string(kMaxImagePixels) + " pixels)");
  }
  if (channels < 1 || channels > kMaxImageChannels) {
    throw InputError(std::string(where) + ": " + std::to_string(channels) +
                     " channels, expected 1.." + std::to_string(kMaxImageChannels));
  }
}

// A rendered output of width x height (written in strips).
inline void CheckOutputSize(int64_t width, int64_t height, std::string_view where) {
  if (width < 1 || height < 1 || width > kMaxOutputSide || height > kMaxOutputSide ||
      width * height > kMaxOutputPixels) {
    throw InputError(std::string(where) + ": output size " + std::to_string(width) + "x" +
                     std::to_string(height) + " outside the limits (1.." +
                     std::to_string(kMaxOutputSide) + " per side, " +
                     std::to_string(kMaxOutputPixels) + " pixels)");
  }
}

}  // namespace rayspace::limits

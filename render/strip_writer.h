// StripWriter: an image file written a strip of scanlines at a time (OpenImageIO
// write_scanlines), for RenderToFiles and MergeParts: memory stays bounded by a
// strip. A file written in any number of strips equals io::WriteImage of the
// whole image. With a band, the file holds only rows [y_begin, y_end) of the
// full image: OpenImageIO's data window inside the full window (EXR keeps both),
// plus string attributes in the header — the part files of render/parts.h.
// A destination named *.npy is written as a NumPy float32 array H x W x C
// (io/npy.h), rows in order, the same bytes as io::WriteImage of the whole image.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "io/image_io.h"

namespace rayspace::render {

struct Band {
  int y_begin = 0;  // rows [y_begin, y_end) of the full image
  int y_end = 0;
  std::vector<std::pair<std::string, std::string>> attributes;  // name, value
};

class StripWriter {
 public:
  StripWriter();
  ~StripWriter();
  StripWriter(const StripWriter&) = delete;
  StripWriter& operator=(const StripWriter&) = delete;

  // Opens `temporary` for a width x height image of `channels` channels stored as
  // `type`, with no timestamp (same inputs, same bytes). `destination` names the
  // file in errors. InputError if the extension has no writer or opening fails.
  // With a band, width x height is the full image and the file holds the band (not
  // for .npy). `channel_names` (empty, or one per channel) as io::WriteImage.
  void Open(const std::filesystem::path& temporary, const std::string& destination, int width,
            int height, int channels, io::PixelType type,
            const std::optional<Band>& band = std::nullopt,
            const std::vector<std::string>& channel_names = {});
  // Writes rows [y_begin, y_end) from `rows` (CV_32F with `channels` channels);
  // strips come top to bottom.
  void Write(int y_begin, int y_end, const cv::Mat& rows);
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rayspace::render

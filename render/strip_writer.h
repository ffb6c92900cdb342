// StripWriter: an image file written a strip of scanlines at a time (OpenImageIO
// write_scanlines), for RenderToFiles: memory stays bounded by a strip.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "io/image_io.h"


namespace rayspace::render {

class StripWriter {
 public:
  StripWriter();
  ~StripWriter();
  StripWriter(const StripWriter&) = delete;
  StripWriter& operator=(const StripWriter&) = delete;

  // Opens `temporary` for a width x height image of `channels` channels stored as
  // `type`, with no timestamp (same inputs, same bytes). `destination` names the
  // file in errors. InputError if the extension has no writer or opening fails.
  void Open(const std::filesystem::path& temporary, const std::string& destination, int width,
            int height, int channels, io::PixelType type);
  // Writes rows [y_begin, y_end) from `rows` (CV_32F with `channels` channels).
  void Write(int y_begin, int y_end, const cv::Mat& rows);
  void Close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rayspace::render

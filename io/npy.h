// NumPy .npy files (format version 1.0) of float32 images, for scripts.
//
// Layout: the 6 bytes "\x93NUMPY", version bytes 1 0, a little-endian uint16
// header length N, then N bytes of an ASCII Python dict
//   {'descr': '<f4', 'fortran_order': False, 'shape': (H, W, C), }
// padded with spaces and ended by '\n' so that the data starts at a multiple of 64
// bytes; then H*W*C little-endian float32 values in C order (row y, column x,
// channel c at index (y*W + x)*C + c), i.e. numpy.load(path) has shape (H, W, C)
// and dtype float32. Reading also accepts shape (H, W) (C = 1).
#pragma once

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>

#include <opencv2/core.hpp>

namespace rayspace::io {

// The complete header (magic to '\n') of an H x W x C float32 array.
std::string NpyHeader(int height, int width, int channels);

// Writes rows of CV_32FC(C) as little-endian float32 (after a header).
void WriteNpyRows(std::ostream& out, const cv::Mat& rows);

// Width, height and channels of a float32 .npy; throws InputError naming the file
// for anything else (other dtypes, Fortran order, other ranks).
struct NpyShape {
  int height = 0, width = 0, channels = 0;
  int64_t data_offset = 0;  // bytes before the values
};
NpyShape ReadNpyShape(const std::filesystem::path& path);

// The whole array as CV_32FC(C).
cv::Mat ReadNpy(const std::filesystem::path& path);

}  // namespace rayspace::io

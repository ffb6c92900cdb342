#include "io/npy.h"

#include <bit>
#include <cstring>
#include <fstream>
#include <regex>
#include <vector>

#include "base/error.h"
#include "base/limits.h"

namespace rayspace::io {
namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;
constexpr size_t kAlignment = 64;

// Little-endian bytes of float32 values, whatever the machine's byte order.
void ToLittleEndian(const float* values, size_t count, char* bytes) {
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(bytes, values, count * sizeof(float));
  } else {
    for (size_t i = 0; i < count; ++i) {
      uint32_t bits;
      std::memcpy(&bits, values + i, 4);
      for (int k = 0; k < 4; ++k) bytes[4 * i + k] = static_cast<char>((bits >> (8 * k)) & 0xff);
    }
  }
}

void FromLittleEndian(const char* bytes, size_t count, float* values) {
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(values, bytes, count * sizeof(float));
  } else {
    for (size_t i = 0; i < count; ++i) {
      uint32_t bits = 0;
      for (int k = 0; k < 4; ++k)
        bits |= uint32_t(static_cast<unsigned char>(bytes[4 * i + k])) << (8 * k);
      std::memcpy(values + i, &bits, 4);
    }
  }
}

}  // namespace

std::string NpyHeader(int height, int width, int channels) {
  RAYSPACE_CHECK(height > 0 && width > 0 && channels > 0);
  std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (" +
                     std::to_string(height) + ", " + std::to_string(width) + ", " +
                     std::to_string(channels) + "), }";
  const size_t unpadded = kMagicSize + 2 + 2 + dict.size() + 1;
  dict.append((kAlignment - unpadded % kAlignment) % kAlignment, ' ');
  dict.push_back('\n');
  RAYSPACE_CHECK(dict.size() <= 0xffff);
  std::string header(kMagic, kMagicSize);
  header.push_back('\x01');
  header.push_back('\x00');
  header.push_back(static_cast<char>(dict.size() & 0xff));
  header.push_back(static_cast<char>(dict.size() >> 8));
  return header + dict;
}

void WriteNpyRows(std::ostream& out, const cv::Mat& rows) {
  RAYSPACE_CHECK(rows.depth() == CV_32F, "npy rows must be float32");
  std::vector<char> bytes(static_cast<size_t>(rows.cols) * rows.channels() * sizeof(float));
  for (int y = 0; y < rows.rows; ++y) {
    ToLittleEndian(rows.ptr<float>(y), static_cast<size_t>(rows.cols) * rows.channels(),
                   bytes.data());
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
}

NpyShape ReadNpyShape(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(path.string() + ": cannot read .npy" +
                     (std::filesystem::exists(path) ? "" : " (no such file)"));
  }
  char start[10];
  if (!in.read(start, 10) || std::memcmp(start, kMagic, kMagicSize) != 0) {
    throw InputError(path.string() + ": not a NumPy .npy file (no \\x93NUMPY magic)");
  }
  if (start[6] != 1 && start[6] != 2 && start[6] != 3) {
    throw InputError(path.string() + ": .npy format version " + std::to_string(int(start[6])) +
                     " (need 1, 2 or 3)");
  }
  size_t length = 0;
  int64_t offset = 10;
  if (start[6] == 1) {
    length = size_t(static_cast<unsigned char>(start[8])) |
             size_t(static_cast<unsigned char>(start[9])) << 8;
  } else {  // versions 2 and 3: a uint32 length
    char more[2];
    if (!in.read(more, 2)) throw InputError(path.string() + ": truncated .npy header");
    const unsigned char b[4] = {
        static_cast<unsigned char>(start[8]), static_cast<unsigned char>(start[9]),
        static_cast<unsigned char>(more[0]), static_cast<unsigned char>(more[1])};
    length = size_t(b[0]) | size_t(b[1]) << 8 | size_t(b[2]) << 16 | size_t(b[3]) << 24;
    offset = 12;
  }
  std::string dict(length, '\0');
  if (length > (1u << 20) || !in.read(dict.data(), static_cast<std::streamsize>(length))) {
    throw InputError(path.string() + ": truncated .npy header");
  }
  std::smatch m;
  if (!std::regex_search(dict, m, std::regex(R"('descr'\s*:\s*'([^']*)')")) || m[1] != "<f4") {
    throw InputError(path.string() + ": .npy descr: expected '<f4' (little-endian float32)" +
                     (m.empty() ? std::string() : ", got '" + m[1].str() + "'"));
  }
  if (!std::regex_search(dict, std::regex(R"('fortran_order'\s*:\s*False)"))) {
    throw InputError(path.string() + ": .npy fortran_order: expected False (C order)");
  }
  if (!std::regex_search(
          dict, m,
          std::regex(
              R"('shape'\s*:\s*\(\s*([0-9]+)\s*,\s*([0-9]+)\s*(,\s*([0-9]+)\s*)?,?\s*\))"))) {
    throw InputError(path.string() + ": .npy shape: expected (H, W) or (H, W, C)");
  }
  NpyShape shape;
  try {
    shape.height = std::stoi(m[1]);
    shape.width = std::stoi(m[2]);
    shape.channels = m[4].matched ? std::stoi(m[4]) : 1;
  } catch (const std::exception&) {
    throw InputError(path.string() + ": .npy shape: dimensions too large");
  }
  if (shape.height <= 0 || shape.width <= 0 || shape.channels <= 0 || shape.channels > 512) {
    throw InputError(path.string() + ": .npy shape: expected positive H, W and 1..512 channels");
  }
  limits::CheckImageSize(shape.width, shape.height, shape.channels, path.string());
  shape.data_offset = offset + static_cast<int64_t>(length);
  return shape;
}

cv::Mat ReadNpy(const std::filesystem::path& path) {
  const NpyShape shape = ReadNpyShape(path);
  std::ifstream in(path, std::ios::binary);
  in.seekg(shape.data_offset);
  cv::Mat image(shape.height, shape.width, CV_32FC(shape.channels));
  std::vector<char> bytes(static_cast<size_t>(shape.width) * shape.channels * sizeof(float));
  for (int y = 0; y < shape.height; ++y) {
    if (!in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()))) {
      throw InputError(path.string() + ": .npy data truncated (shape " +
                       std::to_string(shape.height) + " x " + std::to_string(shape.width) + " x " +
                       std::to_string(shape.channels) + ")");
    }
    FromLittleEndian(bytes.data(), static_cast<size_t>(shape.width) * shape.channels,
                     image.ptr<float>(y));
  }
  return image;
}

}  // namespace rayspace::io

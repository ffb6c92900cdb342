// PngHeaderOnly(width, height): a PNG file whose signature and IHDR chunk (with
// its CRC) claim width x height 8-bit RGB pixels, followed by an empty IDAT and
// IEND: the header reads, the pixels are missing. Shared by the test folders.
#pragma once

#include <cstdint>
#include <string>

namespace rayspace::test_support {

inline std::string PngHeaderOnly(uint32_t width, uint32_t height) {
  const auto be32 = [](uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                       static_cast<char>(v >> 8), static_cast<char>(v)};
  };
  std::string chunk = "IHDR" + be32(width) + be32(height) + std::string("\x08\x02\x00\x00\x00", 5);
  uint32_t crc = 0xffffffffu;
  for (unsigned char c : chunk) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  // An empty IDAT and IEND: the header reads, the pixels are missing.
  const std::string tail = be32(0) + "IDAT" + std::string("\x35\xaf\x06\x1e", 4) + be32(0) +
                           "IEND" + std::string("\xae\x42\x60\x82", 4);
  return std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) + chunk + be32(crc ^ 0xffffffffu) + tail;
}

}  // namespace rayspace::test_support

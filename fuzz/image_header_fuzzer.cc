// Image files through OpenImageIO (io/image_io.h): header checks, then pixels.
// The first byte picks the extension (PNG, EXR, TIFF, JPEG).
#include "fuzz/fuzz_util.h"
#include "io/image_io.h"

#include <OpenImageIO/imageio.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const bool quiet = [] {
    OIIO::attribute("threads", 1);
    return true;
  }();
  (void)quiet;
  static const char* const kNames[] = {"image.png", "image.exr", "image.tif", "image.jpg"};
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  const auto file = rayspace::fuzz::WriteScratch(kNames[data[0] % 4], bytes);
  rayspace::fuzz::Expect([&] {
    rayspace::io::ReadImageHeader(file);
    rayspace::io::ReadImage(file, rayspace::io::PixelType::kUint8);
  });
  return 0;
}

// OpenCV FileStorage intrinsics (calib/opencv_yaml.h): YAML, XML or JSON text.
// The first byte picks the file extension OpenCV sees.
#include "calib/opencv_yaml.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const char* const kNames[] = {"cam.yml", "cam.xml", "cam.json"};
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  const auto file = rayspace::fuzz::WriteScratch(kNames[data[0] % 3], text);
  rayspace::fuzz::Expect([&] { rayspace::calib::ReadOpenCvIntrinsics(file); });
  return 0;
}

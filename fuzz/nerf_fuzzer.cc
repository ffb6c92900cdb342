// NeRF transforms.json (calib/nerf.h): a file -> ImportNerf.
#include "calib/nerf.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto file = rayspace::fuzz::WriteScratch("transforms.json", text);
  rayspace::fuzz::Expect([&] { rayspace::calib::ImportNerf(file, {.check_files = false}); });
  return 0;
}

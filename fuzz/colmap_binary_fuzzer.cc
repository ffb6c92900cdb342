// COLMAP binary model (calib/colmap.h): cameras.bin, "\n====\n", images.bin.
#include "calib/colmap.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto [cameras, images] =
      rayspace::fuzz::SplitTwo({reinterpret_cast<const char*>(data), size});
  const auto dir = rayspace::fuzz::ScratchDir() / "colmap_binary";
  std::filesystem::create_directories(dir);
  rayspace::fuzz::WriteScratch("colmap_binary/cameras.bin", cameras);
  rayspace::fuzz::WriteScratch("colmap_binary/images.bin", images);
  rayspace::calib::ColmapImportOptions options;
  options.check_files = false;
  options.image_dir = "/nonexistent";
  rayspace::fuzz::Expect([&] { rayspace::calib::ImportColmap(dir, options); });
  return 0;
}

// COLMAP binary model (calib/colmap.h): cameras.bin, "\n====\n", images.bin, and
// optionally "\n====\n", points3D.bin.
#include "calib/colmap.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto [cameras, rest] =
      rayspace::fuzz::SplitTwo({reinterpret_cast<const char*>(data), size});
  const auto [images, points] = rayspace::fuzz::SplitTwo(rest);
  const auto dir = rayspace::fuzz::ScratchDir() / "colmap_binary";
  std::filesystem::create_directories(dir);
  rayspace::fuzz::WriteScratch("colmap_binary/cameras.bin", cameras);
  rayspace::fuzz::WriteScratch("colmap_binary/images.bin", images);
  std::filesystem::remove(dir / "points3D.bin");
  if (rest.size() > images.size())
    rayspace::fuzz::WriteScratch("colmap_binary/points3D.bin", points);
  rayspace::calib::ColmapImportOptions options;
  options.check_files = false;
  options.image_dir = "/nonexistent";
  rayspace::fuzz::Expect([&] { rayspace::calib::ImportColmap(dir, options); });
  return 0;
}

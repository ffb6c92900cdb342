// COLMAP text model (calib/colmap.h): cameras.txt, "\n====\n", images.txt, and
// optionally "\n====\n", points3D.txt.
#include "calib/colmap.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto [cameras, rest] =
      rayspace::fuzz::SplitTwo({reinterpret_cast<const char*>(data), size});
  const auto [images, points] = rayspace::fuzz::SplitTwo(rest);
  const auto dir = rayspace::fuzz::ScratchDir() / "colmap_text";
  std::filesystem::create_directories(dir);
  rayspace::fuzz::WriteScratch("colmap_text/cameras.txt", cameras);
  rayspace::fuzz::WriteScratch("colmap_text/images.txt", images);
  std::filesystem::remove(dir / "points3D.txt");
  if (rest.size() > images.size()) rayspace::fuzz::WriteScratch("colmap_text/points3D.txt", points);
  rayspace::calib::ColmapImportOptions options;
  options.check_files = false;
  options.image_dir = "/nonexistent";
  rayspace::fuzz::Expect([&] { rayspace::calib::ImportColmap(dir, options); });
  return 0;
}

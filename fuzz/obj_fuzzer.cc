// OBJ + MTL scenes (scene/scene.h: LoadObjScene): scene.obj, "\n====\n", scene.mtl.
#include "fuzz/fuzz_util.h"
#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto [obj, mtl] = rayspace::fuzz::SplitTwo({reinterpret_cast<const char*>(data), size});
  const auto file = rayspace::fuzz::WriteScratch("scene.obj", obj);
  rayspace::fuzz::WriteScratch("scene.mtl", mtl);
  rayspace::fuzz::Expect([&] { rayspace::scene::LoadObjScene(file); });
  return 0;
}

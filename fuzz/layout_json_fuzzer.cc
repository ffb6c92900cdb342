// Layout files (mosaic/io/layout_json.h): JSON text -> LayoutFromJson, and the
// accepted layout written back (LayoutToJson).
#include "fuzz/fuzz_util.h"
#include "io/json_io.h"
#include "mosaic/io/layout_json.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  rayspace::fuzz::Expect([&] {
    const nlohmann::json root = rayspace::io::ParseJsonText(text, "layout.json");
    const rayspace::mosaic::Layout layout =
        rayspace::mosaic::LayoutFromJson(root, "/nonexistent", "layout.json");
    rayspace::mosaic::LayoutToJson(layout, "/nonexistent").dump();
  });
  return 0;
}

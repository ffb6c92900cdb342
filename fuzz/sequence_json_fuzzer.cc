// Sequence files (calib/sequence.h): JSON text -> SequenceFromJson.
#include "calib/sequence.h"
#include "fuzz/fuzz_util.h"
#include "io/json_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  rayspace::fuzz::Expect([&] {
    const nlohmann::json root = rayspace::io::ParseJsonText(text, "views.json");
    const rayspace::calib::Sequence sequence = rayspace::calib::SequenceFromJson(
        root, "/nonexistent", "views.json", {.check_files = false});
    rayspace::calib::SequenceToJson(sequence, "/nonexistent").dump();
  });
  return 0;
}

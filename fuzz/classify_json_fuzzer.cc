// `rayspace glc classify` input (glc/io/classify_json.h): JSON -> ClassifyJson.
#include "fuzz/fuzz_util.h"
#include "glc/io/classify_json.h"
#include "io/json_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  rayspace::fuzz::Expect([&] {
    const nlohmann::json input = rayspace::io::ParseJsonText(text, "cases.json");
    rayspace::glc::io::ClassifyJson(input, "cases.json", {.details = (size % 2) == 1}).dump();
  });
  return 0;
}

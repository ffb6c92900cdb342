// Animation specs (apps/animation.h): JSON text -> AnimationSpecFromJson, and the
// frame file names of the accepted spec.
#include "apps/animation.h"
#include "fuzz/fuzz_util.h"
#include "io/json_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  rayspace::fuzz::Expect([&] {
    const nlohmann::json root = rayspace::io::ParseJsonText(text, "animation.json");
    const rayspace::apps::AnimationSpec spec =
        rayspace::apps::AnimationSpecFromJson(root, "/nonexistent", "animation.json");
    for (int frame : {0, spec.frame_count - 1}) {
      for (const auto& sweep : spec.sweeps)
        rayspace::apps::SweepView(sweep, frame, spec.frame_count);
      rayspace::apps::FrameFileName(spec.output_pattern, frame);
    }
  });
  return 0;
}

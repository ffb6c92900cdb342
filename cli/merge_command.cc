// `rayspace merge PART... -o OUT`: assemble the part files of one render
// (rayspace render --part K/N) into the final image (render/parts.h).
#include <iostream>
#include <string>
#include <vector>

#include "cli/command.h"
#include "cli/library.h"
#include "render/parts.h"

namespace rayspace::cli {
namespace {

void Add(CLI::App& app) {
  auto* parts = Keep(std::vector<std::filesystem::path>());
  auto* output = Keep(std::filesystem::path());
  auto* pixel_type = Keep(std::string());
  auto* options = Keep(render::MergeOptions());
  app.add_option("parts", *parts, "Part files (EXR) of one render, in any order")->required();
  app.add_option("-o,--output", *output, "Output image (PNG 8/16-bit, TIFF 16-bit, EXR)")
      ->required();
  app.add_option("--pixel-type", *pixel_type,
                 "Output pixel type: uint8, uint16, half, float (default: PNG uint8, TIFF "
                 "uint16, EXR half)")
      ->check(CLI::IsMember({"uint8", "uint16", "half", "float"}));
  app.add_option("--strip-rows", options->strip_rows, "Rows read and written at once")
      ->capture_default_str();
  const CommonOptions* common = &AddCommonOptions(app);
  app.callback([parts, output, pixel_type, options, common] {
    options->pixel_type = Library().pixel_type_from_name(*pixel_type);
    options->quiet = common->quiet;
    const render::PartHeader merged = Library().merge_parts(*parts, *output, *options);
    if (!common->quiet) {
      std::cerr << "merge: " << merged.info.part.count << " parts -> " << output->string() << " ("
                << merged.width << "x" << merged.full_height << ")\n";
    }
  });
}

const bool registered = RegisterCommand(
    {"merge", "Assemble the part files of a render (render --part K/N) into one image", &Add});

}  // namespace
}  // namespace rayspace::cli

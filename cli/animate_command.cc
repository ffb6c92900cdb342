// `rayspace animate SPEC -o DIR`: faux-animation frames from a turntable layout
// whose fragments sweep their source view (apps/animation.h).
#include <iostream>
#include <string>

#include "cli/command.h"
#include "cli/library.h"
#include "apps/animation.h"

namespace rayspace::cli {
namespace {

void Add(CLI::App& app) {
  auto* job = Keep(apps::AnimationJob());
  app.add_option("spec", job->spec, "Animation spec JSON (see docs: turntable)")->required();
  app.add_option("-o,--output", job->output_dir,
                 "Output directory (frames and report.json); must be new or empty")
      ->required();
  app.add_flag("--force", job->force, "Write into a non-empty output directory");
  const CommonOptions* common = &AddCommonOptions(app);
  app.callback([job, common] {
    job->quiet = common->quiet;
    const nlohmann::json report = Library().run_animation(*job);
    if (!common->quiet) {
      std::cerr << "animate: " << report["frames"].get<int>() << " frames, "
                << report["violations_total"].get<int64_t>() << " Table 2 violations, "
                << report["timings"]["seconds_per_frame"].get<double>() << " s/frame -> "
                << job->output_dir.string() << "\n";
    }
    for (const auto& warning : report.value("warnings", nlohmann::json::array())) {
      std::cerr << "rayspace: warning: " << warning.get<std::string>() << "\n";
    }
  });
}

const bool registered = RegisterCommand(
    {"animate", "Render faux-animation frames: layout fragments sweeping turntable views",
     &Add});

}  // namespace
}  // namespace rayspace::cli

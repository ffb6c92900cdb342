// `rayspace animate SPEC -o DIR [--video FILE.mp4] [--fps F] [--contact-sheet FILE.png]`:
// faux-animation frames (and optionally an H.264 video and a contact sheet of
// them) from a turntable layout whose fragments sweep their source view
// (apps/animation.h).
#include <iostream>
#include <string>

#include "apps/animation.h"
#include "cli/command.h"
#include "cli/library.h"

namespace rayspace::cli {
namespace {

void Add(CLI::App& app) {
  auto* job = Keep(apps::AnimationJob());
  app.add_option("spec", job->spec, "Animation spec JSON (see docs: turntable)")->required();
  app.add_option("-o,--output", job->output_dir,
                 "Output directory (frames and report.json); must be new or empty")
      ->required();
  app.add_flag("--force", job->force,
               "Write into a non-empty output directory; overwrite --video/--contact-sheet");
  app.add_option("--video", job->video,
                 "Also write the frames as an H.264 MP4 (FILE.mp4), with the frames or not at all");
  auto* fps = Keep(0.0);
  const CLI::Option* fps_option =
      app.add_option("--fps", *fps, "Video frame rate (default: the spec's \"fps\", else 12)");
  app.add_option("--contact-sheet", job->contact_sheet,
                 "Also write every frame as a thumbnail in one grid PNG (FILE.png)");
  const CommonOptions* common = &AddCommonOptions(app);
  app.callback([job, common, fps, fps_option] {
    job->quiet = common->quiet;
    if (fps_option->count() > 0) job->fps = *fps;
    const nlohmann::json report = Library().run_animation(*job);
    if (!common->quiet) {
      std::cerr << "animate: " << report["frames"].get<int>() << " frames, "
                << report["violations_total"].get<int64_t>() << " Table 2 violations, "
                << report["timings"]["seconds_per_frame"].get<double>() << " s/frame -> "
                << job->output_dir.string();
      if (report.contains("video")) std::cerr << ", " << job->video.string();
      if (report.contains("contact_sheet")) std::cerr << ", " << job->contact_sheet.string();
      std::cerr << "\n";
    }
    for (const auto& warning : report.value("warnings", nlohmann::json::array())) {
      std::cerr << "rayspace: warning: " << warning.get<std::string>() << "\n";
    }
  });
}

const bool registered = RegisterCommand(
    {"animate",
     "Render faux-animation frames (and an MP4, a contact sheet): fragments sweeping turntable "
     "views",
     &Add});

}  // namespace
}  // namespace rayspace::cli

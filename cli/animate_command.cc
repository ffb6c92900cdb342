// `rayspace animate SPEC -o DIR [--video FILE.mp4] [--fps F] [--contact-sheet FILE.png]
// [--part K/N | --merge]`: faux-animation frames (and optionally an H.264 video and
// a contact sheet of them) from a turntable layout whose fragments sweep their
// source view, or a part of the frames and the merge of the parts (apps/animation.h).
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
  auto* part = Keep(std::string());
  CLI::Option* part_option = app.add_option(
      "--part", *part,
      "Render only part K of N of the frames into DIR (shared by the parts; then --merge; "
      "docs/cluster.md)");
  CLI::Option* merge_option = app.add_flag(
      "--merge", job->merge,
      "Once every part has finished: write DIR/report.json (and --video, --contact-sheet)");
  part_option->excludes(merge_option);
  const CommonOptions* common = &AddCommonOptions(app);
  app.callback([job, common, fps, fps_option, part] {
    job->quiet = common->quiet;
    if (fps_option->count() > 0) job->fps = *fps;
    if (!part->empty()) job->part = Library().parse_part(*part, "--part");
    const nlohmann::json report = Library().run_animation(*job);
    if (job->part) {
      if (!common->quiet) {
        const nlohmann::json& range = report["frames_range"];
        std::cerr << "animate: part " << *part << ": frames " << range[0].get<int>() + 1 << " to "
                  << range[1].get<int>() << " -> " << job->output_dir.string() << "\n";
      }
      return;
    }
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

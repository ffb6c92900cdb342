// `rayspace depth SEQUENCE -o DIR [--part K/N | --merge]`: depth and confidence
// maps for every view, estimated from the images (depth/depth_job.h), or a part
// of the views and the merge of the parts (apps/depth_parts.h).
#include <iostream>
#include <string>
#include <vector>

#include "apps/depth_parts.h"
#include "base/error.h"
#include "cli/command.h"
#include "cli/library.h"
#include "depth/depth_job.h"

namespace rayspace::cli {
namespace {

void Add(CLI::App& app) {
  auto* job = Keep(depth::DepthJob());
  auto* range = Keep(std::vector<double>());
  depth::DepthOptions& o = job->options;
  app.add_option("sequence", job->sequence, "Sequence file (views.json)")->required();
  app.add_option("-o,--output", job->output,
                 "Output directory (new or empty): depth/, confidence/, views.json, report.json")
      ->required();
  app.add_option("--neighbours", o.neighbours, "Views matched against each view (1-16)")
      ->capture_default_str();
  app.add_option("--window", o.window, "Matching window side (px, odd, 3-31)")
      ->capture_default_str();
  app.add_option("--hypotheses", o.hypotheses, "Depth planes swept per view (8-1024)")
      ->capture_default_str();
  app.add_option("--scale", o.scale,
                 "Matching resolution as a fraction of the image size (0-1], upsampled after")
      ->capture_default_str();
  app.add_option("--consistency", o.consistency,
                 "Relative depth agreement a neighbour must confirm (0-1)")
      ->capture_default_str();
  app.add_option("--smoothing", o.smoothing,
                 "Low-pass sigma (px, 0-8) before matching; 0 for photographs (docs/depth.md)")
      ->capture_default_str();
  app.add_option("--depth-range", *range,
                 "NEAR FAR (m) instead of the range found from the cameras and a coarse sweep")
      ->expected(2);
  auto* part = Keep(std::string());
  auto* merge = Keep(false);
  CLI::Option* part_option =
      app.add_option("--part", *part,
                     "Estimate only part K of N of the views into DIR (shared by the parts; "
                     "then --merge; docs/cluster.md)");
  CLI::Option* merge_option = app.add_flag(
      "--merge", *merge,
      "Once every part has finished: write DIR/views.json and report.json (same knobs)");
  part_option->excludes(merge_option);
  const CommonOptions* common = &AddCommonOptions(app);
  app.callback([job, range, part, merge, common] {
    if (range->size() == 2) job->options.depth_range = std::make_pair((*range)[0], (*range)[1]);
    job->options.quiet = common->quiet;
    if (!part->empty()) {
      const apps::DepthPartResult result =
          Library().run_depth_part(*job, Library().parse_part(*part, "--part"));
      if (!common->quiet) {
        std::cerr << "depth: part " << *part << ": views " << result.views.begin + 1 << " to "
                  << result.views.end << " -> " << job->output.string() << "\n";
      }
      return;
    }
    const depth::DepthJobResult result =
        *merge ? Library().merge_depth_parts(*job) : Library().run_depth_job(*job);
    if (!common->quiet) {
      double coverage = 0;
      for (const auto& view : result.report["views"]) coverage += view["coverage"].get<double>();
      std::cerr << "depth: " << result.sequence.views.size() << " views, mean coverage "
                << coverage / std::max<size_t>(1, result.sequence.views.size()) << "\n";
    }
  });
}

const bool registered = RegisterCommand(
    {"depth", "Estimate depth and confidence maps for every view from the images", &Add});

}  // namespace
}  // namespace rayspace::cli

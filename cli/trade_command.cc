// `rayspace trade LAYOUT -o DIR`: render a layout under a grid of settings and
// measure time against accuracy (apps/trade.h).
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "apps/trade.h"
#include "cli/command.h"
#include "cli/library.h"

namespace rayspace::cli {
namespace {

void Add(CLI::App& app) {
  auto* options = Keep(apps::TradeOptions());
  auto* target = Keep(double(0));
  app.add_option("layout", options->layout, "Layout JSON (see docs: layout format)")->required();
  app.add_option("-o,--output", options->output, "Output directory (trade.json, .csv, .png)")
      ->required();
  app.add_option("--repeat", options->repeat, "Timed runs per configuration (median)")
      ->capture_default_str();
  app.add_option("--sweep", options->sweeps,
                 "KEY=V1,V2,... replaces a knob's values (cell_px, supersampling, views, "
                 "proxy=plane,depth_maps); repeatable");
  CLI::Option* target_option = app.add_option(
      "--target-db", *target, "Report the fastest configuration reaching this PSNR (dB)");
  const CommonOptions* common = &AddCommonOptions(app);
  app.callback([options, target, target_option, common] {
    if (target_option->count() > 0) options->target_db = *target;
    options->quiet = common->quiet;
    options->threads = ThreadCount();
    const apps::TradeResult result = Library().run_trade(*options);
    if (common->quiet) return;
    size_t front = 0;
    for (const apps::TradeRow& row : result.rows) front += row.pareto ? 1 : 0;
    std::cerr << "rayspace trade: " << result.rows.size() << " configurations, " << front
              << " on the Pareto front; wrote " << options->output.string()
              << "/trade.{json,csv,png}\n";
    if (options->target_db) {
      if (result.target_row) {
        const apps::TradeRow& row = result.rows[*result.target_row];
        std::cerr << "fastest reaching " << *options->target_db
                  << " dB: " << Library().short_label(row.config) << " (" << *row.psnr_db << " dB, "
                  << row.seconds << " s)\n";
      } else {
        std::cerr << "no configuration reaches " << *options->target_db << " dB\n";
      }
    }
  });
}

const bool registered = RegisterCommand(
    {"trade", "Measure a layout's speed-accuracy trade over a grid of settings", &Add});

}  // namespace
}  // namespace rayspace::cli

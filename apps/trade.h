// `rayspace trade LAYOUT -o DIR`: the speed-accuracy trade of a layout,
// measured. The layout is rendered under a grid of settings (the knobs below);
// each configuration is timed (median wall time of `repeat` runs of: mesh build,
// light-field set-up, render in memory — no file output) and compared with a
// truth (apps/accuracy.h, "compared" pixels):
//  - synthetic sequences (metadata scene + seed, as `rayspace synth` and
//    `rayspace demo` write): the very rays of each configuration's mesh ray
//    traced in the scene, sampled as the sources were (the sequence's
//    supersampling), exactly what `rayspace render --ground-truth` writes;
//  - other sequences: the most accurate configuration of the grid (smallest
//    cell, most samples, most views, depth maps if every view has one), stated
//    in the output; its own row has no PSNR.
//
// Knobs (--sweep KEY=V1,V2,... replaces a knob's values; the layout's own value
// is always added, so that exactly one row is the layout's own configuration):
//   cell_px        mesh cell size in pixels, or auto default auto,8,16,32
//   supersampling  samples per pixel axis            default 1,2
//   views          light-field views per ray (k)     default 1,2,4
//   proxy          plane | depth_maps                default both (depth_maps only if
//                                                    every view has a depth map)
//
// Output (written at the end, each file atomically): DIR/trade.json
//   {"layout", "truth": {...}, "timing": "...", "repeat", "threads", "knobs": {...},
//    "rows": [{"config": {knob: value}, "seconds", "runs_s": [...], "psnr_db",
//              "ray_lookup_psnr_db", "ssim", "unseen_pixels", "pareto",
//              "layout_default"}, ...],
//    "target": {"psnr_db", "row", "config"}  (with target_db)}
// DIR/trade.csv (one line per row) and DIR/trade.png (PLplot: seconds, log
// scale, against PSNR; the Pareto front drawn, every point labelled).
// A row is on the Pareto front if no other row is at least as fast and at least
// as accurate and better in one of the two.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lightfield/light_field.h"
#include "mosaic/layout.h"

namespace rayspace::apps {

// TradeConfig::cell_px of adapted cells ("cell_px": "auto", mosaic/adaptive_cells.h).
inline constexpr int kAutoCells = 0;

struct TradeConfig {
  int cell_px = 16;  // or kAutoCells
  int supersampling = 1;
  int views = 2;
  lightfield::DepthProxy proxy = lightfield::DepthProxy::kPlane;
  bool operator==(const TradeConfig&) const = default;
};
// The layout with a configuration's cells: uniform ones of cell_px, or for
// kAutoCells adapted ones (the layout's own adaptive settings, else the defaults).
mosaic::Layout WithCells(const mosaic::Layout& layout, int cell_px);

// "c16 s1 k2 depth" (plot labels).
std::string ShortLabel(const TradeConfig& config);
nlohmann::json ToJson(const TradeConfig& config);
// Inverse of ToJson; InputError naming `where` and the field.
TradeConfig TradeConfigFromJson(const nlohmann::json& json, const std::string& where);

struct TradeOptions {
  std::filesystem::path layout;
  std::filesystem::path output;     // DIR
  int repeat = 3;                   // >= 1
  std::vector<std::string> sweeps;  // "KEY=V1,V2,..."
  std::optional<double> target_db;
  size_t cache_bytes = size_t{512} << 20;
  int threads = 0;  // reported only (the CLI sets the pools)
  bool quiet = false;
};

struct TradeRow {
  TradeConfig config;
  double seconds = 0;  // median of runs_s
  std::vector<double> runs_s;
  std::optional<double> psnr_db;             // all compared pixels; none for the reference
  std::optional<double> ray_lookup_psnr_db;  // transition bands (ray-looked-up pixels)
  std::optional<double> ssim;
  int64_t unseen_pixels = 0;  // covered pixels no source view sees
  bool pareto = false;
  bool layout_default = false;
  bool reference = false;  // the truth of a real sequence
};

struct TradeResult {
  std::vector<TradeRow> rows;
  std::optional<size_t> target_row;  // fastest row reaching target_db
  nlohmann::json json;               // what trade.json holds
};

// Runs the sweep (see the file comment). Throws InputError for a bad layout,
// sweep, repeat count or output directory before anything is rendered; nothing
// is written to DIR unless everything succeeded.
TradeResult RunTrade(const TradeOptions& options);

// Sets TradeRow::pareto (rows without PSNR are never on the front).
void MarkPareto(std::vector<TradeRow>& rows);
// The fastest row whose PSNR is at least `db`; none if no row reaches it.
std::optional<size_t> FastestReaching(const std::vector<TradeRow>& rows, double db);

// `rayspace render --quality`: a configuration chosen from a trade.json.
//   fast: the fastest row; best: the most accurate row; auto: the fastest row
//   reaching target_db if given, else the fastest row within 1 dB of the best.
enum class Quality { kFast, kBest, kAuto };
struct QualityChoice {
  TradeConfig config;
  double psnr_db = 0;
  double seconds = 0;
  std::string reason;
};
// InputError naming `where` (the trade.json) for a malformed table or no row
// reaching target_db.
QualityChoice ChooseQuality(const nlohmann::json& trade, Quality quality,
                            std::optional<double> target_db, const std::string& where);

}  // namespace rayspace::apps

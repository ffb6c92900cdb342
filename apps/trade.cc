#include "apps/trade.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "apps/accuracy.h"
#include "apps/radiance_options.h"
#include "apps/trade_plot.h"
#include "base/error.h"
#include "calib/sequence.h"
#include "io/atomic_file.h"
#include "io/json_io.h"
#include "io/progress.h"
#include "mosaic/io/layout_json.h"
#include "mosaic/layout.h"
#include "mosaic/ray_mesh.h"
#include "mosaic/tiling_check.h"
#include "render/tiler.h"
#include "scene/scene.h"
#include "scene/synth.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string ProxyName(lightfield::DepthProxy proxy) {
  return proxy == lightfield::DepthProxy::kDepthMaps ? "depth_maps" : "plane";
}

// Knob values, sorted and unique (cell_px: kAutoCells first).
struct Grid {
  std::vector<int> cell_px = {kAutoCells, 8, 16, 32};
  std::vector<int> supersampling = {1, 2};
  std::vector<int> views = {1, 2, 4};
  std::vector<lightfield::DepthProxy> proxy = {lightfield::DepthProxy::kPlane,
                                               lightfield::DepthProxy::kDepthMaps};
};

template <typename T>
void AddUnique(std::vector<T>& values, const T& value) {
  if (std::find(values.begin(), values.end(), value) == values.end()) values.push_back(value);
  std::sort(values.begin(), values.end());
}

std::vector<int> ParseInts(const std::string& sweep, const std::vector<std::string>& items, int lo,
                           int hi) {
  std::vector<int> values;
  for (const std::string& item : items) {
    size_t used = 0;
    int value = 0;
    try {
      value = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || item.empty() || value < lo || value > hi) {
      throw InputError("--sweep " + sweep + ": \"" + item + "\": expected an integer in " +
                       std::to_string(lo) + ".." + std::to_string(hi));
    }
    AddUnique(values, value);
  }
  return values;
}

void ApplySweep(const std::string& sweep, Grid* grid, std::set<std::string>* swept) {
  const size_t equals = sweep.find('=');
  if (equals == std::string::npos || equals == 0 || equals + 1 == sweep.size()) {
    throw InputError("--sweep " + sweep + ": expected KEY=V1,V2,...");
  }
  const std::string key = sweep.substr(0, equals);
  std::vector<std::string> items;
  std::stringstream list(sweep.substr(equals + 1));
  for (std::string item; std::getline(list, item, ',');) items.push_back(item);
  if (!swept->insert(key).second)
    throw InputError("--sweep " + sweep + ": " + key + " given twice");
  if (key == "cell_px") {
    std::vector<std::string> sizes;
    grid->cell_px.clear();
    for (const std::string& item : items) {
      if (item == "auto") {
        AddUnique(grid->cell_px, kAutoCells);
      } else {
        sizes.push_back(item);
      }
    }
    if (!sizes.empty()) {
      for (int cell : ParseInts(sweep, sizes, 1, 4096)) AddUnique(grid->cell_px, cell);
    }
  } else if (key == "supersampling") {
    grid->supersampling = ParseInts(sweep, items, 1, 16);
  } else if (key == "views") {
    grid->views = ParseInts(sweep, items, 1, 64);
  } else if (key == "proxy") {
    grid->proxy.clear();
    for (const std::string& item : items) {
      if (item == "plane") {
        AddUnique(grid->proxy, lightfield::DepthProxy::kPlane);
      } else if (item == "depth_maps") {
        AddUnique(grid->proxy, lightfield::DepthProxy::kDepthMaps);
      } else {
        throw InputError("--sweep " + sweep + ": \"" + item + "\": expected plane or depth_maps");
      }
    }
  } else {
    throw InputError("--sweep " + sweep + ": unknown knob \"" + key +
                     "\" (expected cell_px, supersampling, views or proxy)");
  }
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// A mesh and its labels, per cell size.
struct MeshEntry {
  mosaic::RayMesh mesh;
  mosaic::TilingReport tiling;
  PixelLabels labels;
};

struct Rendered {
  cv::Mat rgba, coverage;
};

nlohmann::json OptionalJson(const std::optional<double>& value) {
  return value ? nlohmann::json(*value) : nlohmann::json();
}

std::string CsvNumber(const std::optional<double>& value) {
  if (!value) return "";
  std::ostringstream out;
  out.precision(6);
  out << *value;
  return out.str();
}

// "auto" or the cell size.
std::string CellName(int cell_px) {
  return cell_px == kAutoCells ? std::string("auto") : std::to_string(cell_px);
}

}  // namespace

mosaic::Layout WithCells(const mosaic::Layout& layout, int cell_px) {
  mosaic::Layout out = layout;
  if (cell_px == kAutoCells) {
    if (!out.adaptive_cells) out.adaptive_cells.emplace();
  } else {
    out.cell_px = cell_px;
    out.adaptive_cells.reset();
  }
  return out;
}

std::string ShortLabel(const TradeConfig& c) {
  return "c" + CellName(c.cell_px) + " s" + std::to_string(c.supersampling) + " k" +
         std::to_string(c.views) +
         (c.proxy == lightfield::DepthProxy::kDepthMaps ? " depth" : " plane");
}

nlohmann::json ToJson(const TradeConfig& c) {
  return {{"cell_px", c.cell_px == kAutoCells ? nlohmann::json("auto") : nlohmann::json(c.cell_px)},
          {"supersampling", c.supersampling},
          {"views", c.views},
          {"proxy", ProxyName(c.proxy)}};
}

TradeConfig TradeConfigFromJson(const nlohmann::json& json, const std::string& where) {
  TradeConfig c;
  const nlohmann::json& cell = io::RequireField(json, "cell_px", where);
  c.cell_px = cell == "auto" ? kAutoCells : io::RequireInt(cell, io::FieldName(where, "cell_px"));
  c.supersampling = io::RequireInt(io::RequireField(json, "supersampling", where),
                                   io::FieldName(where, "supersampling"));
  c.views = io::RequireInt(io::RequireField(json, "views", where), io::FieldName(where, "views"));
  const std::string proxy =
      io::RequireString(io::RequireField(json, "proxy", where), io::FieldName(where, "proxy"));
  if (proxy == "plane") {
    c.proxy = lightfield::DepthProxy::kPlane;
  } else if (proxy == "depth_maps") {
    c.proxy = lightfield::DepthProxy::kDepthMaps;
  } else {
    throw InputError(io::FieldName(where, "proxy") + ": expected plane or depth_maps, got \"" +
                     proxy + "\"");
  }
  if ((c.cell_px < 1 && c.cell_px != kAutoCells) || c.supersampling < 1 || c.supersampling > 16 ||
      c.views < 1) {
    throw InputError(where +
                     ": expected cell_px >= 1 or \"auto\", supersampling 1..16, views >= 1");
  }
  return c;
}

void MarkPareto(std::vector<TradeRow>& rows) {
  for (TradeRow& row : rows) {
    row.pareto = false;
    if (!row.psnr_db) continue;
    bool dominated = false;
    for (const TradeRow& other : rows) {
      if (&other == &row || !other.psnr_db) continue;
      const bool no_worse = other.seconds <= row.seconds && *other.psnr_db >= *row.psnr_db;
      const bool better = other.seconds < row.seconds || *other.psnr_db > *row.psnr_db;
      if (no_worse && better) {
        dominated = true;
        break;
      }
    }
    row.pareto = !dominated;
  }
}

std::optional<size_t> FastestReaching(const std::vector<TradeRow>& rows, double db) {
  std::optional<size_t> best;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].psnr_db || *rows[i].psnr_db < db) continue;
    if (!best || rows[i].seconds < rows[*best].seconds) best = i;
  }
  return best;
}

TradeResult RunTrade(const TradeOptions& options) {
  // --- Options, layout, sequence, grid: every input error before any work.
  if (options.repeat < 1) throw InputError("--repeat: expected 1 or more");
  if (options.target_db && !std::isfinite(*options.target_db)) {
    throw InputError("--target-db: expected a finite number");
  }
  const fs::path dir = fs::absolute(options.output).lexically_normal();
  io::CheckOutputDirectory(dir, io::ExistingOutput::kWritable);
  Grid grid;
  std::set<std::string> swept;
  for (const std::string& sweep : options.sweeps) ApplySweep(sweep, &grid, &swept);
  mosaic::Layout layout = mosaic::LoadLayout(options.layout);
  if (const auto& model = layout.radiance.model) {
    throw InputError(layout.where + ": " + model->Field() +
                     ": the layout ray traces a 3D model; trade measures light-field settings "
                     "of a sequence against its ray-traced truth");
  }
  const calib::Sequence sequence = calib::LoadSequence(layout.sequence);
  // The proxy plane (and the depth fallback) every row shares; the rows vary views
  // and proxy.
  const ResolvedRadiance radiance = ResolveRadiance(&layout, sequence, options.cache_bytes);
  const bool all_depth = std::all_of(sequence.views.begin(), sequence.views.end(),
                                     [](const calib::View& v) { return v.depth.has_value(); });
  if (!all_depth) {
    if (swept.count("proxy") &&
        std::count(grid.proxy.begin(), grid.proxy.end(), lightfield::DepthProxy::kDepthMaps)) {
      throw InputError("--sweep proxy=depth_maps: the sequence " + layout.sequence.string() +
                       " has views without a depth map");
    }
    grid.proxy = {lightfield::DepthProxy::kPlane};
  }
  TradeConfig own;
  own.cell_px = layout.adaptive_cells ? kAutoCells : layout.cell_px;
  own.supersampling = layout.supersampling;
  own.views = layout.radiance.views;
  if (layout.radiance.views_auto) {  // the layout's own row: what render would choose
    ResolvedRadiance chosen = radiance;
    lightfield::LightField field(sequence, radiance.options);
    ResolveViews(layout, mosaic::BuildMesh(layout, sequence), true, &field, &chosen);
    own.views = chosen.options.views;
  }
  switch (layout.radiance.proxy) {
    case mosaic::ProxyChoice::kAuto:
      own.proxy = all_depth ? lightfield::DepthProxy::kDepthMaps : lightfield::DepthProxy::kPlane;
      break;
    case mosaic::ProxyChoice::kDepthMaps:
      if (!all_depth) {
        throw InputError(layout.where + ": radiance.proxy: depth_maps, but the sequence " +
                         layout.sequence.string() + " has views without a depth map");
      }
      own.proxy = lightfield::DepthProxy::kDepthMaps;
      break;
    case mosaic::ProxyChoice::kPlane:
      own.proxy = lightfield::DepthProxy::kPlane;
      break;
  }
  AddUnique(grid.cell_px, own.cell_px);
  AddUnique(grid.supersampling, own.supersampling);
  AddUnique(grid.views, own.views);
  AddUnique(grid.proxy, own.proxy);

  std::vector<TradeRow> rows;
  for (int cell : grid.cell_px) {
    for (int ss : grid.supersampling) {
      for (int views : grid.views) {
        for (lightfield::DepthProxy proxy : grid.proxy) {
          TradeRow row;
          row.config = {cell, ss, views, proxy};
          row.layout_default = row.config == own;
          rows.push_back(row);
        }
      }
    }
  }

  // Truth: the synthetic scene, or the grid's most accurate configuration.
  const nlohmann::json& metadata = sequence.metadata;
  const bool synthetic = metadata.is_object() && metadata.contains("scene") &&
                         metadata["scene"].is_string() && metadata.contains("seed") &&
                         metadata["seed"].is_number_unsigned();
  std::unique_ptr<scene::Scene> scene;
  int truth_supersampling = grid.supersampling.back();
  nlohmann::json truth_json;
  std::optional<size_t> reference;
  if (synthetic) {
    if (metadata.contains("supersampling") && metadata["supersampling"].is_number_integer()) {
      truth_supersampling = std::clamp(metadata["supersampling"].get<int>(), 1, 16);
    }
    scene = scene::LoadSceneByName(metadata["scene"].get<std::string>(),
                                   metadata["seed"].get<uint64_t>());
    truth_json = {{"kind", "ray_traced"},
                  {"scene", metadata["scene"]},
                  {"seed", metadata["seed"]},
                  {"supersampling", truth_supersampling},
                  {"rays", "each row's own mesh (the rays that row renders), no copy path"}};
  } else {
    // The smallest uniform cell (adapted cells only approximate the finest grid).
    const int finest = grid.cell_px.size() > 1 && grid.cell_px.front() == kAutoCells
                           ? grid.cell_px[1]
                           : grid.cell_px.front();
    TradeConfig best{finest, grid.supersampling.back(), grid.views.back(), grid.proxy.back()};
    for (size_t i = 0; i < rows.size(); ++i) {
      if (rows[i].config == best) reference = i;
    }
    RAYSPACE_CHECK(reference.has_value());
    rows[*reference].reference = true;
    truth_json = {{"kind", "reference_configuration"},
                  {"config", ToJson(best)},
                  {"why",
                   "the sequence has no synthetic scene to ray trace; the grid's most "
                   "accurate configuration stands in for the truth"}};
  }

  // --- Meshes (per cell size) and, for synthetic sequences, their truths.
  std::map<int, MeshEntry> meshes;
  for (int cell : grid.cell_px) {
    MeshEntry entry;
    entry.mesh = mosaic::BuildMesh(WithCells(layout, cell), sequence);
    entry.tiling = mosaic::CheckTiling(entry.mesh);
    entry.labels = LabelPixels(entry.mesh, entry.tiling, true);
    meshes.emplace(cell, std::move(entry));
  }
  render::RenderOptions base;
  base.uncovered_transparent = layout.uncovered_transparent;
  base.uncovered_rgb = layout.uncovered_rgb;
  base.export_coverage = true;
  base.quiet = true;

  const int64_t steps = static_cast<int64_t>(rows.size()) * options.repeat +
                        (synthetic ? static_cast<int64_t>(grid.cell_px.size()) : 0);
  io::Progress progress("trade", steps, options.quiet);
  std::map<int, Rendered> truths;  // by cell size (synthetic)
  if (synthetic) {
    render::RenderOptions truth_options = base;
    truth_options.supersampling = truth_supersampling;
    truth_options.use_copy_path = false;
    for (auto& [cell, entry] : meshes) {
      render::RenderResult truth = render::Render(entry.mesh, *scene, nullptr, truth_options);
      truths[cell] = {truth.rgba, truth.coverage};
      progress.Advance();
    }
  }

  // --- Timed renders. The reference (real sequences) goes first.
  std::vector<size_t> order(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) order[i] = i;
  if (reference) std::swap(order[0], order[*reference]);
  Rendered reference_image;
  for (size_t i : order) {
    TradeRow& row = rows[i];
    Rendered last;
    for (int r = 0; r < options.repeat; ++r) {
      const auto start = Clock::now();
      const mosaic::RayMesh mesh =
          mosaic::BuildMesh(WithCells(layout, row.config.cell_px), sequence);
      lightfield::LightFieldOptions light = radiance.options;
      light.views = row.config.views;
      light.proxy = row.config.proxy;
      light.plane_fallback =
          row.config.proxy == lightfield::DepthProxy::kDepthMaps && radiance.estimated_depth;
      const lightfield::LightField field(sequence, light);
      render::RenderOptions render_options = base;
      render_options.supersampling = row.config.supersampling;
      render::RenderResult result = render::Render(mesh, field, &field, render_options);
      row.runs_s.push_back(std::chrono::duration<double>(Clock::now() - start).count());
      last = {result.rgba, result.coverage};
      progress.Advance();
    }
    row.seconds = Median(row.runs_s);
    const MeshEntry& entry = meshes.at(row.config.cell_px);
    if (row.reference) {
      reference_image = last;
      continue;
    }
    const Rendered& truth = synthetic ? truths.at(row.config.cell_px) : reference_image;
    const AccuracyReport accuracy =
        MeasureAccuracy(last.rgba, last.coverage, truth.rgba, truth.coverage, entry.labels);
    row.psnr_db = accuracy.all.psnr_db;
    row.ray_lookup_psnr_db = accuracy.ray_lookup.psnr_db;
    row.ssim = accuracy.all.ssim;
    row.unseen_pixels = accuracy.unseen;
  }
  MarkPareto(rows);

  // --- Report.
  TradeResult result;
  nlohmann::json knobs = {
      {"cell_px", grid.cell_px}, {"supersampling", grid.supersampling}, {"views", grid.views}};
  knobs["proxy"] = nlohmann::json::array();
  for (auto proxy : grid.proxy) knobs["proxy"].push_back(ProxyName(proxy));
  nlohmann::json json;
  json["layout"] = fs::absolute(options.layout).lexically_normal().string();
  json["truth"] = truth_json;
  json["timing"] =
      "median wall time of repeated runs of: mesh build, light-field set-up (cold image "
      "cache), render in memory (no file output)";
  json["repeat"] = options.repeat;
  json["threads"] = options.threads;
  json["knobs"] = knobs;
  json["rows"] = nlohmann::json::array();
  std::ostringstream csv;
  csv << "cell_px,supersampling,views,proxy,seconds,psnr_db,ray_lookup_psnr_db,ssim,"
         "unseen_pixels,pareto,layout_default\n";
  for (const TradeRow& row : rows) {
    nlohmann::json r = {{"config", ToJson(row.config)},
                        {"seconds", row.seconds},
                        {"runs_s", row.runs_s},
                        {"psnr_db", OptionalJson(row.psnr_db)},
                        {"ray_lookup_psnr_db", OptionalJson(row.ray_lookup_psnr_db)},
                        {"ssim", OptionalJson(row.ssim)},
                        {"unseen_pixels", row.unseen_pixels},
                        {"pareto", row.pareto},
                        {"layout_default", row.layout_default}};
    if (row.reference) r["reference"] = true;
    json["rows"].push_back(r);
    csv << CellName(row.config.cell_px) << "," << row.config.supersampling << ","
        << row.config.views << "," << ProxyName(row.config.proxy) << "," << CsvNumber(row.seconds)
        << "," << CsvNumber(row.psnr_db) << "," << CsvNumber(row.ray_lookup_psnr_db) << ","
        << CsvNumber(row.ssim) << "," << row.unseen_pixels << "," << (row.pareto ? 1 : 0) << ","
        << (row.layout_default ? 1 : 0) << "\n";
  }
  if (options.target_db) {
    result.target_row = FastestReaching(rows, *options.target_db);
    nlohmann::json target = {{"psnr_db", *options.target_db}};
    if (result.target_row) {
      target["row"] = *result.target_row;
      target["config"] = ToJson(rows[*result.target_row].config);
      target["seconds"] = rows[*result.target_row].seconds;
      target["reached_db"] = *rows[*result.target_row].psnr_db;
    } else {
      target["row"] = nullptr;
      target["why"] = "no configuration of the grid reaches it";
    }
    json["target"] = target;
  }

  // --- Write: the plot first (the step most likely to fail), each file atomic.
  io::EnsureDirectory(dir);
  std::string title = layout.where;
  if (const size_t slash = title.find_last_of('/'); slash != std::string::npos) {
    title = title.substr(slash + 1);
  }
  PlotTrade(rows, "rayspace trade: " + title, dir / "trade.png");
  io::WriteTextFileAtomic(dir / "trade.csv", csv.str());
  io::WriteJsonFileAtomic(dir / "trade.json", json);
  result.rows = std::move(rows);
  result.json = std::move(json);
  return result;
}

QualityChoice ChooseQuality(const nlohmann::json& trade, Quality quality,
                            std::optional<double> target_db, const std::string& where) {
  const nlohmann::json& rows_json =
      io::RequireArray(io::RequireField(trade, "rows", where), io::FieldName(where, "rows"));
  std::vector<TradeRow> rows;
  for (size_t i = 0; i < rows_json.size(); ++i) {
    const std::string at = io::IndexName(io::FieldName(where, "rows"), i);
    TradeRow row;
    row.config = TradeConfigFromJson(io::RequireField(rows_json[i], "config", at),
                                     io::FieldName(at, "config"));
    row.seconds = io::RequireFiniteNumber(io::RequireField(rows_json[i], "seconds", at),
                                          io::FieldName(at, "seconds"));
    const nlohmann::json& psnr = io::RequireField(rows_json[i], "psnr_db", at);
    if (!psnr.is_null()) row.psnr_db = io::RequireFiniteNumber(psnr, io::FieldName(at, "psnr_db"));
    rows.push_back(row);
  }
  std::optional<size_t> fastest, best;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].psnr_db) continue;
    if (!fastest || rows[i].seconds < rows[*fastest].seconds) fastest = i;
    if (!best || *rows[i].psnr_db > *rows[*best].psnr_db) best = i;
  }
  if (!best) throw InputError(where + ": rows: no row with a psnr_db");
  size_t chosen = *best;
  std::string reason;
  switch (quality) {
    case Quality::kFast:
      chosen = *fastest;
      reason = "fastest measured configuration";
      break;
    case Quality::kBest:
      reason = "most accurate measured configuration";
      break;
    case Quality::kAuto: {
      std::ostringstream why;
      if (target_db) {
        const auto reaching = FastestReaching(rows, *target_db);
        if (!reaching) {
          why << where << ": no configuration reaches " << *target_db << " dB (best "
              << *rows[*best].psnr_db << " dB)";
          throw InputError(why.str());
        }
        chosen = *reaching;
        why << "fastest measured configuration reaching " << *target_db << " dB";
      } else {
        chosen = *FastestReaching(rows, *rows[*best].psnr_db - 1.0);
        why << "fastest measured configuration within 1 dB of the best (" << *rows[*best].psnr_db
            << " dB)";
      }
      reason = why.str();
      break;
    }
  }
  return {rows[chosen].config, *rows[chosen].psnr_db, rows[chosen].seconds, reason};
}

}  // namespace rayspace::apps

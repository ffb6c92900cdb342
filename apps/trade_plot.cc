#include "apps/trade_plot.h"

#include <plplot.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/error.h"
#include "io/atomic_file.h"

namespace rayspace::apps {
namespace {

constexpr const char* kDevice = "pngcairo";

bool HasDevice(const std::string& name) {
  // plgFileDevs fills caller-owned arrays of *count entries (at most).
  std::vector<const char*> menu(128, nullptr), devices(128, nullptr);
  const char** menu_ptr = menu.data();
  const char** devices_ptr = devices.data();
  int count = static_cast<int>(devices.size());
  plgFileDevs(&menu_ptr, &devices_ptr, &count);
  for (int i = 0; i < count && i < static_cast<int>(devices.size()); ++i) {
    if (devices_ptr[i] != nullptr && name == devices_ptr[i]) return true;
  }
  return false;
}

// Colour map 0 entries used below.
enum Colour { kBackground = 0, kInk = 1, kPoint = 2, kFront = 3, kOwn = 4, kGrid = 5 };

}  // namespace

void PlotTrade(const std::vector<TradeRow>& rows, const std::string& title,
               const std::filesystem::path& png) {
  std::vector<const TradeRow*> points;
  for (const TradeRow& row : rows) {
    if (row.psnr_db && row.seconds > 0) points.push_back(&row);
  }
  // PLplot keeps global state: one plot at a time.
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  if (!HasDevice(kDevice)) {
    throw std::runtime_error(std::string("PLplot has no \"") + kDevice +
                             "\" device: install plplot-driver-cairo");
  }
  double x_min = 1e300, x_max = -1e300, y_min = 1e300, y_max = -1e300;
  for (const TradeRow* row : points) {
    x_min = std::min(x_min, std::log10(row->seconds));
    x_max = std::max(x_max, std::log10(row->seconds));
    y_min = std::min(y_min, *row->psnr_db);
    y_max = std::max(y_max, *row->psnr_db);
  }
  if (points.empty()) x_min = -1, x_max = 1, y_min = 0, y_max = 1;
  // Margins: labels run to the right of their points.
  const double x_span = std::max(x_max - x_min, 0.3), y_span = std::max(y_max - y_min, 1.0);
  x_min -= 0.05 * x_span;
  x_max += 0.30 * x_span;
  y_min -= 0.06 * y_span;
  y_max += 0.06 * y_span;

  io::WriteFileAtomic(png, [&](const std::filesystem::path& temporary) {
    plsdev(kDevice);
    plsfnam(temporary.c_str());
    plspage(0, 0, 1200, 800, 0, 0);
    plscol0(kBackground, 255, 255, 255);
    plscol0(kInk, 0, 0, 0);
    plscol0(kPoint, 90, 90, 90);
    plscol0(kFront, 200, 30, 30);
    plscol0(kOwn, 20, 80, 200);
    plscol0(kGrid, 210, 210, 210);
    plinit();
    pladv(0);
    plvpor(0.08, 0.97, 0.09, 0.92);
    plwind(x_min, x_max, y_min, y_max);
    plschr(0, 0.9);
    plcol0(kGrid);
    plbox("g", 0, 0, "g", 0, 0);
    plcol0(kInk);
    plbox("bcnstl", 0, 0, "bcnstv", 0, 0);
    pllab("wall time per render (s, log scale)", "PSNR vs ray-traced truth (dB)", title.c_str());

    // Pareto front, fastest first.
    std::vector<const TradeRow*> front;
    for (const TradeRow* row : points) {
      if (row->pareto) front.push_back(row);
    }
    std::sort(front.begin(), front.end(),
              [](const TradeRow* a, const TradeRow* b) { return a->seconds < b->seconds; });
    if (front.size() >= 2) {
      std::vector<PLFLT> fx, fy;
      for (const TradeRow* row : front) {
        fx.push_back(std::log10(row->seconds));
        fy.push_back(*row->psnr_db);
      }
      plcol0(kFront);
      plwidth(2.0);
      plline(static_cast<PLINT>(fx.size()), fx.data(), fy.data());
      plwidth(1.0);
    }
    // Points and labels.
    plschr(0, 0.55);
    for (const TradeRow* row : points) {
      PLFLT x = std::log10(row->seconds), y = *row->psnr_db;
      const Colour colour = row->layout_default ? kOwn : row->pareto ? kFront : kPoint;
      plcol0(colour);
      plssym(0, row->layout_default || row->pareto ? 1.3 : 0.9);
      plpoin(1, &x, &y, row->layout_default ? 6 : 17);
      std::string label = ShortLabel(row->config);
      if (row->layout_default) label += " (layout)";
      plptex(x + 0.012 * (x_max - x_min), y, 1, 0, 0, label.c_str());
    }
    // Legend, bottom right (slow and inaccurate: the emptiest corner).
    plschr(0, 0.7);
    const PLFLT lx = x_max - 0.02 * (x_max - x_min);
    PLFLT ly = y_min + 0.11 * (y_max - y_min);
    plcol0(kFront);
    plptex(lx, ly, 1, 0, 1, "red: Pareto front (no row is faster and more accurate)");
    ly -= 0.04 * (y_max - y_min);
    plcol0(kOwn);
    plptex(lx, ly, 1, 0, 1, "blue square: the layout's own configuration");
    ly -= 0.04 * (y_max - y_min);
    plcol0(kInk);
    plptex(lx, ly, 1, 0, 1, "c: mesh cell px, s: samples per axis, k: views per ray, proxy");
    plend();
    if (!std::filesystem::exists(temporary)) {
      throw InputError(png.string() + ": PLplot wrote no file");
    }
  });
}

}  // namespace rayspace::apps

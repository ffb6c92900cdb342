#include "apps/trade_plot.h"

#include <plplot.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>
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

// A rectangle in plot (world) coordinates.
struct Box {
  double x0, x1, y0, y1;
  double Overlap(const Box& o) const {
    return std::max(0.0, std::min(x1, o.x1) - std::max(x0, o.x0)) *
           std::max(0.0, std::min(y1, o.y1) - std::max(y0, o.y0));
  }
};

// Where a point's label goes: next to the point where it covers no other label
// and no point (right, left, above and below it first, then further up or down
// with a leader line); where every place is taken, the least covered one.
class LabelPlacer {
 public:
  // char_w, char_h: a character's size in world units; window: the plot's.
  LabelPlacer(double char_w, double char_h, const Box& window)
      : char_w_(char_w), char_h_(char_h), window_(window) {}

  void AddPoint(double x, double y) {
    points_.push_back({x - 0.6 * char_w_, x + 0.6 * char_w_, y - 0.4 * char_h_, y + 0.4 * char_h_});
  }
  // A region no label may cover (the legend).
  void Reserve(const Box& box) { points_.push_back(box); }

  struct Place {
    double x, y;  // plptex reference point
    double just;  // 0: text starts at x, 1: ends at x
    bool leader;  // away from its point: draw a line to it
  };

  Place Put(double x, double y, size_t chars) {
    const double w = chars * char_w_, h = 1.3 * char_h_, gap = 1.2 * char_w_;
    std::vector<Place> candidates = {{x + gap, y, 0, false},     {x - gap, y, 1, false},
                                     {x + gap, y + h, 0, false}, {x + gap, y - h, 0, false},
                                     {x - gap, y + h, 1, false}, {x - gap, y - h, 1, false}};
    for (int k = 2; k <= 8; ++k) {
      for (const double sign : {1.0, -1.0}) {
        candidates.push_back({x + gap, y + sign * k * h, 0, true});
        candidates.push_back({x - gap, y + sign * k * h, 1, true});
      }
    }
    double best_cover = std::numeric_limits<double>::infinity();
    Place best = candidates.front();
    Box best_box{};
    for (const Place& place : candidates) {
      const double left = place.just == 0 ? place.x : place.x - w;
      const Box box{left, left + w, place.y - 0.5 * h, place.y + 0.5 * h};
      double cover = 0;
      if (box.x0 < window_.x0 || box.x1 > window_.x1 || box.y0 < window_.y0 ||
          box.y1 > window_.y1) {
        cover += w * h;  // outside the plot: as bad as a label on top
      }
      for (const Box& other : labels_) cover += other.Overlap(box);
      for (const Box& other : points_) cover += other.Overlap(box);
      if (cover < best_cover) {
        best_cover = cover;
        best = place;
        best_box = box;
      }
      if (cover == 0) break;
    }
    labels_.push_back(best_box);
    return best;
  }

 private:
  double char_w_, char_h_;
  Box window_;
  std::vector<Box> labels_, points_;
};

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
    // Points, then their labels: the layout's own and the front placed first.
    plschr(0, 0.55);
    PLFLT default_mm = 0, char_mm = 0, page_x0 = 0, page_x1 = 0, page_y0 = 0, page_y1 = 0;
    plgchr(&default_mm, &char_mm);
    plgspa(&page_x0, &page_x1, &page_y0, &page_y1);
    // World units per mm inside the viewport set above (0.89 x 0.83 of the page);
    // this font's characters are at most about 0.68 of their height wide.
    const double x_per_mm = (x_max - x_min) / (0.89 * (page_x1 - page_x0));
    const double y_per_mm = (y_max - y_min) / (0.83 * (page_y1 - page_y0));
    LabelPlacer placer(0.68 * char_mm * x_per_mm, char_mm * y_per_mm, {x_min, x_max, y_min, y_max});
    // The legend's corner (drawn below).
    placer.Reserve({x_max - 0.45 * (x_max - x_min), x_max, y_min, y_min + 0.14 * (y_max - y_min)});
    for (const TradeRow* row : points) {
      PLFLT x = std::log10(row->seconds), y = *row->psnr_db;
      const Colour colour = row->layout_default ? kOwn : row->pareto ? kFront : kPoint;
      plcol0(colour);
      plssym(0, row->layout_default || row->pareto ? 1.3 : 0.9);
      plpoin(1, &x, &y, row->layout_default ? 6 : 17);
      placer.AddPoint(x, y);
    }
    std::vector<const TradeRow*> order = points;
    std::stable_sort(order.begin(), order.end(), [](const TradeRow* a, const TradeRow* b) {
      return std::pair(!a->layout_default, !a->pareto) < std::pair(!b->layout_default, !b->pareto);
    });
    for (const TradeRow* row : order) {
      PLFLT x = std::log10(row->seconds), y = *row->psnr_db;
      std::string label = ShortLabel(row->config);
      if (row->layout_default) label += " (layout)";
      const LabelPlacer::Place place = placer.Put(x, y, label.size());
      plcol0(row->layout_default ? kOwn : row->pareto ? kFront : kPoint);
      if (place.leader) {
        PLFLT lx[2] = {x, place.x}, ly[2] = {y, place.y};
        plwidth(0.5);
        plline(2, lx, ly);
        plwidth(1.0);
      }
      plptex(place.x, place.y, 1, 0, place.just, label.c_str());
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

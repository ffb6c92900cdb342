// The trade plot (DIR/trade.png of `rayspace trade`), drawn with PLplot
// (Debian libplplot-dev; the PNG comes from its Cairo driver, plplot-driver-cairo):
// wall time (seconds, log scale) on x, PSNR (dB) on y, one point per row, the
// Pareto front joined by a line, the layout's own configuration marked, every
// point labelled with its configuration (ShortLabel). Rows without PSNR are left
// out.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "apps/trade.h"

namespace rayspace::apps {

// Writes `png` atomically (1200x800 pixels). Throws std::runtime_error if
// PLplot's PNG driver is not installed, InputError if the file cannot be written.
void PlotTrade(const std::vector<TradeRow>& rows, const std::string& title,
               const std::filesystem::path& png);

}  // namespace rayspace::apps

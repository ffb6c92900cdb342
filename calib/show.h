// What a sequence looks like: a text summary and a picture of the camera path
// (`rayspace calib show`).
#pragma once

#include <filesystem>
#include <string>

#include <opencv2/core.hpp>

#include "calib/sequence.h"

namespace rayspace::calib {

// Several lines: kind, number of views, image sizes, focal lengths, distortion,
// the bounding box of the camera centres, path length and spacing, look
// directions (angle below the horizon), turntable radius, depth/mask counts.
std::string SummarizeSequence(const Sequence& sequence);

struct PlotOptions {
  int panel_size = 600;      // pixels per panel (square); the image is 2 panels wide
  double frustum_depth = 0;  // world length of the drawn frusta; 0 = 8% of the extent
  int max_frusta = 120;      // frusta drawn for at most this many (evenly chosen) views
};

// RGB CV_8UC3 image: left the centres and frusta seen from above (x right, y up),
// right seen from the side (the horizontal direction of largest spread right, z
// up). Colour runs from blue (first view) to red (last view). Throws InputError
// for an empty sequence.
cv::Mat PlotSequence(const Sequence& sequence, const PlotOptions& options = {});

// PlotSequence written as PNG (atomically).
void WriteSequencePlot(const Sequence& sequence, const std::filesystem::path& png,
                       const PlotOptions& options = {});

}  // namespace rayspace::calib

// --width, --height, --focal and --fov: the virtual camera of the commands that
// generate camera paths (`calib path`, `synth`).
#pragma once

#include <CLI/CLI.hpp>

#include "calib/path.h"

namespace rayspace::cli {

inline void AddImageOptions(CLI::App& app, calib::ImageOptions& image) {
  app.add_option("--width", image.width, "Image width [px]")->capture_default_str();
  app.add_option("--height", image.height, "Image height [px]")->capture_default_str();
  app.add_option("--focal", image.focal_px, "Focal length [px] (0 = from --fov)")
      ->capture_default_str();
  app.add_option("--fov", image.horizontal_fov_deg, "Horizontal field of view [deg]")
      ->capture_default_str();
}

}  // namespace rayspace::cli

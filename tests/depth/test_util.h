// Helpers shared by the depth tests: temporary folders, a small synthetic city
// flight with its true depth maps, running the CLI.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "calib/path.h"
#include "calib/sequence.h"
#include "scene/scene.h"
#include "scene/synth.h"
#include "tests/run_rayspace.h"
#include "tests/temp_dir.h"

namespace rayspace::depth::testing {

using test_support::ReadWholeFile;
using test_support::TempDir;

// A nadir flight along +x over the city at 80 m, image right = direction of
// travel (the demo's flight), `frames` views `spacing` m apart centred on x = 0.
// Returns the sequence as written (views.json in `dir`, true depth maps set).
inline calib::Sequence SynthesizeCityFlight(const std::filesystem::path& dir, int width, int height,
                                            int frames, double spacing) {
  calib::FlightPathOptions path;
  path.from = {-spacing * (frames - 1) / 2, 0};
  path.to = {spacing * (frames - 1) / 2, 0};
  path.altitude = 80;
  path.frame_count = frames;
  path.pitch_deg = 90;
  path.heading_offset_deg = 90;
  path.image.width = width;
  path.image.height = height;
  path.image.horizontal_fov_deg = 60;
  static const std::unique_ptr<scene::Scene> city = scene::MakeBuiltinScene("city", 1);
  calib::Sequence sequence;
  sequence.kind = calib::SequenceKind::kFlightPath;
  scene::SynthOutputOptions output;
  output.directory = dir;
  output.supersampling = 2;
  output.quiet = true;
  return scene::WriteSyntheticSequence(*city, calib::GenerateFlightPath(path), std::move(sequence),
                                       output);
}

using CommandResult = test_support::RayspaceRun;

inline CommandResult Rayspace(const TempDir& dir, const std::string& args) {
  return test_support::RunRayspace(args, dir.path());
}

}  // namespace rayspace::depth::testing

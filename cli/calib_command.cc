// `rayspace calib`: camera paths, sequence import, checkerboard calibration, show.
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "base/error.h"
#include "calib/path.h"
#include "calib/sequence.h"
#include "calib/show.h"
#include "cli/command.h"

namespace rayspace::cli {
namespace {

namespace fs = std::filesystem;

// "X,Y" style options arrive as vectors; check their length here.
Eigen::Vector2d Vec2(const std::vector<double>& v, const char* option) {
  if (v.size() != 2) throw InputError(std::string(option) + ": expected X,Y");
  return {v[0], v[1]};
}
Eigen::Vector3d Vec3(const std::vector<double>& v, const char* option) {
  if (v.size() != 3) throw InputError(std::string(option) + ": expected X,Y,Z");
  return {v[0], v[1], v[2]};
}

void AddImageOptions(CLI::App& app, calib::ImageOptions& image) {
  app.add_option("--width", image.width, "Image width [px]")->capture_default_str();
  app.add_option("--height", image.height, "Image height [px]")->capture_default_str();
  app.add_option("--focal", image.focal_px, "Focal length [px] (0 = from --fov)")->capture_default_str();
  app.add_option("--fov", image.horizontal_fov_deg, "Horizontal field of view [deg]")->capture_default_str();
}

void AddPathCommands(CLI::App& calib) {
  CLI::App* path = calib.add_subcommand("path", "Generate a virtual camera path (exact poses)");
  path->require_subcommand(1);

  // --- flight ---------------------------------------------------------------
  struct Flight {
    calib::FlightPathOptions options;
    std::string shape = "line";
    std::vector<double> from{-100, 0}, to{100, 0}, arc_center{0, 0}, waypoints;
    bool depth = false;
    fs::path output;
  };
  auto* flight_state = new Flight();  // lives as long as the process
  CLI::App* flight = path->add_subcommand(
      "flight", "Flight path: line, arc or Catmull-Rom curve through waypoints");
  auto& f = *flight_state;
  flight->add_option("--shape", f.shape, "line | arc | waypoints")
      ->check(CLI::IsMember({"line", "arc", "waypoints"}))
      ->capture_default_str();
  flight->add_option("--from", f.from, "Line start X,Y [m]")->delimiter(',')->expected(2);
  flight->add_option("--to", f.to, "Line end X,Y [m]")->delimiter(',')->expected(2);
  flight->add_option("--altitude", f.options.altitude, "Altitude (z) of line and arc [m]")->capture_default_str();
  flight->add_option("--arc-center", f.arc_center, "Arc centre X,Y [m]")->delimiter(',')->expected(2);
  flight->add_option("--arc-radius", f.options.arc_radius, "Arc radius [m]")->capture_default_str();
  flight->add_option("--arc-start", f.options.arc_start_deg, "Arc start angle [deg from +x]")->capture_default_str();
  flight->add_option("--arc-end", f.options.arc_end_deg, "Arc end angle [deg] (< start: clockwise)")->capture_default_str();
  flight->add_option("--waypoint", f.waypoints, "Waypoint X,Y,Z [m] (repeat; shape waypoints)")
      ->delimiter(',')
      ->allow_extra_args(false);
  flight->add_option("--frames", f.options.frame_count, "Number of frames (0 = use --spacing)")->capture_default_str();
  flight->add_option("--spacing", f.options.spacing, "Frame spacing along the path [m] (with --frames 0)");
  flight->add_option("--pitch", f.options.pitch_deg, "Look angle below the horizon [deg] (90 = nadir)")->capture_default_str();
  flight->add_option("--heading-offset", f.options.heading_offset_deg,
                     "Look direction relative to travel [deg] (+90 left, -90 right)")->capture_default_str();
  AddImageOptions(*flight, f.options.image);
  flight->add_flag("--depth", f.depth, "Also name depth maps (depth/<id>.exr) in the views");
  flight->add_option("-o,--output", f.output, "Output sequence file (views.json)")->required();
  AddCommonOptions(*flight);
  flight->callback([flight_state] {
    Flight& s = *flight_state;
    if (s.shape == "line") s.options.shape = calib::FlightShape::kLine;
    if (s.shape == "arc") s.options.shape = calib::FlightShape::kArc;
    if (s.shape == "waypoints") s.options.shape = calib::FlightShape::kWaypoints;
    s.options.from = Vec2(s.from, "--from");
    s.options.to = Vec2(s.to, "--to");
    s.options.arc_center = Vec2(s.arc_center, "--arc-center");
    if (s.waypoints.size() % 3 != 0) throw InputError("--waypoint: expected X,Y,Z per waypoint");
    for (size_t i = 0; i < s.waypoints.size(); i += 3) {
      s.options.waypoints.emplace_back(s.waypoints[i], s.waypoints[i + 1], s.waypoints[i + 2]);
    }
    const fs::path base = fs::absolute(s.output).parent_path();
    calib::SaveSequence(calib::MakeFlightPathSequence(s.options, base, s.depth), s.output);
  });

  // --- turntable --------------------------------------------------------------
  struct Table {
    calib::TurntableOptions options;
    std::vector<double> center{0, 0, 0}, axis{0, 0, 1};
    bool depth = false;
    fs::path output;
  };
  auto* table_state = new Table();
  auto& t = *table_state;
  CLI::App* table = path->add_subcommand("turntable", "Cameras on a circle around an object, looking at its centre");
  table->add_option("--center", t.center, "Object centre X,Y,Z [m]")->delimiter(',')->expected(3);
  table->add_option("--axis", t.axis, "Turntable axis X,Y,Z")->delimiter(',')->expected(3);
  table->add_option("--radius", t.options.radius, "Distance from the centre [m]")->capture_default_str();
  table->add_option("--elevation", t.options.elevation_deg, "Elevation above the turntable plane [deg]")->capture_default_str();
  table->add_option("--start", t.options.start_deg, "First angle [deg]")->capture_default_str();
  table->add_option("--end", t.options.end_deg, "Last angle [deg] (start+360 = full turn)")->capture_default_str();
  table->add_option("--frames", t.options.frame_count, "Number of frames")->capture_default_str();
  AddImageOptions(*table, t.options.image);
  table->add_flag("--depth", t.depth, "Also name depth maps (depth/<id>.exr) in the views");
  table->add_option("-o,--output", t.output, "Output sequence file (views.json)")->required();
  AddCommonOptions(*table);
  table->callback([table_state] {
    Table& s = *table_state;
    s.options.center = Vec3(s.center, "--center");
    s.options.axis = Vec3(s.axis, "--axis");
    const fs::path base = fs::absolute(s.output).parent_path();
    calib::SaveSequence(calib::MakeTurntableSequence(s.options, base, s.depth), s.output);
  });
}

void AddShowCommand(CLI::App& calib) {
  struct Show {
    fs::path input, plot;
    bool check_files = false;
    int panel = 600;
  };
  auto* state = new Show();
  CLI::App* show = calib.add_subcommand("show", "Summary of a sequence file, and a plot of its cameras");
  show->add_option("sequence", state->input, "Sequence file (views.json)")->required();
  show->add_option("--plot", state->plot, "Write a PNG of the cameras from above and from the side");
  show->add_option("--panel-size", state->panel, "Plot panel size [px]")->capture_default_str();
  show->add_flag("--check-files", state->check_files, "Also check that images exist and match the cameras");
  AddCommonOptions(*show);
  show->callback([state] {
    const calib::Sequence sequence = calib::LoadSequence(state->input, {.check_files = state->check_files});
    std::cout << calib::SummarizeSequence(sequence);
    if (!state->plot.empty()) {
      calib::PlotOptions options;
      options.panel_size = state->panel;
      calib::WriteSequencePlot(sequence, state->plot, options);
    }
  });
}

void AddCalibCommand(CLI::App& app) {
  app.require_subcommand(1);
  AddPathCommands(app);
  AddShowCommand(app);
}

const bool registered = RegisterCommand(
    {"calib", "Cameras: paths, import (COLMAP, NeRF, OpenCV), checkerboard calibration, show",
     &AddCalibCommand});

}  // namespace
}  // namespace rayspace::cli

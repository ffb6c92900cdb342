// `rayspace calib`: camera paths, sequence import, checkerboard calibration, show.
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "base/error.h"
#include "calib/checkerboard.h"
#include "calib/colmap.h"
#include "calib/nerf.h"
#include "calib/opencv_yaml.h"
#include "calib/path.h"
#include "calib/sequence.h"
#include "calib/show.h"
#include "cli/command.h"
#include "cli/image_options.h"
#include "cli/library.h"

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
  auto* flight_state = Keep(Flight());
  CLI::App* flight = path->add_subcommand(
      "flight", "Flight path: line, arc or Catmull-Rom curve through waypoints");
  auto& f = *flight_state;
  flight->add_option("--shape", f.shape, "line | arc | waypoints")
      ->check(CLI::IsMember({"line", "arc", "waypoints"}))
      ->capture_default_str();
  flight->add_option("--from", f.from, "Line start X,Y [m]")->delimiter(',')->expected(2);
  flight->add_option("--to", f.to, "Line end X,Y [m]")->delimiter(',')->expected(2);
  flight->add_option("--length", f.options.line_length,
                     "Line length [m] from --from along --heading (instead of --to)");
  flight
      ->add_option("--heading", f.options.line_heading_deg,
                   "Line heading [deg from +x towards +y] (with --length)")
      ->capture_default_str();
  flight->add_option("--altitude", f.options.altitude, "Altitude (z) of line and arc [m]")
      ->capture_default_str();
  flight->add_option("--arc-center", f.arc_center, "Arc centre X,Y [m]")
      ->delimiter(',')
      ->expected(2);
  flight->add_option("--arc-radius", f.options.arc_radius, "Arc radius [m]")->capture_default_str();
  flight->add_option("--arc-start", f.options.arc_start_deg, "Arc start angle [deg from +x]")
      ->capture_default_str();
  flight->add_option("--arc-end", f.options.arc_end_deg, "Arc end angle [deg] (< start: clockwise)")
      ->capture_default_str();
  flight->add_option("--waypoint", f.waypoints, "Waypoint X,Y,Z [m] (repeat; shape waypoints)")
      ->delimiter(',')
      ->allow_extra_args(false);
  flight->add_option("--frames", f.options.frame_count, "Number of frames (0 = use --spacing)")
      ->capture_default_str();
  flight->add_option("--spacing", f.options.spacing,
                     "Frame spacing along the path [m] (with --frames 0)");
  flight
      ->add_option("--pitch", f.options.pitch_deg,
                   "Look angle below the horizon [deg] (90 = nadir)")
      ->capture_default_str();
  flight
      ->add_option("--heading-offset", f.options.heading_offset_deg,
                   "Look direction relative to travel [deg] (+90 left, -90 right)")
      ->capture_default_str();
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
    Library().save_sequence(Library().make_flight_path_sequence(s.options, base, s.depth),
                            s.output);
  });

  // --- turntable --------------------------------------------------------------
  struct Table {
    calib::TurntableOptions options;
    std::vector<double> center{0, 0, 0}, axis{0, 0, 1};
    bool depth = false;
    fs::path output;
  };
  auto* table_state = Keep(Table());
  auto& t = *table_state;
  CLI::App* table = path->add_subcommand(
      "turntable", "Cameras on a circle around an object, looking at its centre");
  table->add_option("--center", t.center, "Object centre X,Y,Z [m]")->delimiter(',')->expected(3);
  table->add_option("--axis", t.axis, "Turntable axis X,Y,Z")->delimiter(',')->expected(3);
  table->add_option("--radius", t.options.radius, "Distance from the centre [m]")
      ->capture_default_str();
  table
      ->add_option("--elevation", t.options.elevation_deg,
                   "Elevation above the turntable plane [deg]")
      ->capture_default_str();
  table->add_option("--start", t.options.start_deg, "First angle [deg]")->capture_default_str();
  table->add_option("--end", t.options.end_deg, "Last angle [deg] (start+360 = full turn)")
      ->capture_default_str();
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
    Library().save_sequence(Library().make_turntable_sequence(s.options, base, s.depth), s.output);
  });
}

void AddShowCommand(CLI::App& calib) {
  struct Show {
    fs::path input, plot;
    bool check_files = false;
    int panel = 600;
  };
  auto* state = Keep(Show());
  CLI::App* show =
      calib.add_subcommand("show", "Summary of a sequence file, and a plot of its cameras");
  show->add_option("sequence", state->input, "Sequence file (views.json)")->required();
  show->add_option("--plot", state->plot,
                   "Write a PNG of the cameras from above and from the side");
  show->add_option("--panel-size", state->panel, "Plot panel size [px]")->capture_default_str();
  show->add_flag("--check-files", state->check_files,
                 "Also check that images exist and match the cameras");
  AddCommonOptions(*show);
  show->callback([state] {
    const calib::Sequence sequence =
        Library().load_sequence(state->input, {.check_files = state->check_files});
    std::cout << Library().summarize_sequence(sequence);
    if (!state->plot.empty()) {
      calib::PlotOptions options;
      options.panel_size = state->panel;
      Library().write_sequence_plot(sequence, state->plot, options);
    }
  });
}

void AddImportCommand(CLI::App& calib) {
  struct Import {
    fs::path colmap, nerf, opencv, poses, images, output;
    bool no_check_files = false;
  };
  auto* state = Keep(Import());
  CLI::App* import = calib.add_subcommand(
      "import",
      "Convert a COLMAP model, a NeRF transforms.json or OpenCV intrinsics + poses to a sequence");
  auto* colmap = import->add_option("--colmap", state->colmap,
                                    "COLMAP model folder (cameras/images .txt or .bin)");
  auto* nerf = import->add_option("--nerf", state->nerf, "NeRF transforms.json");
  auto* opencv =
      import->add_option("--opencv", state->opencv,
                         "OpenCV FileStorage intrinsics (camera_matrix, distortion_coefficients)");
  colmap->excludes(nerf)->excludes(opencv);
  nerf->excludes(opencv);
  import->add_option("--poses", state->poses, "With --opencv: JSON pose list (see docs)")
      ->needs(opencv);
  import
      ->add_option("--images", state->images,
                   "With --colmap: folder the image names are relative to")
      ->needs(colmap);
  import->add_flag("--no-check-files", state->no_check_files, "Do not require the images to exist");
  import->add_option("-o,--output", state->output, "Output sequence file (views.json)")->required();
  AddCommonOptions(*import);
  import->callback([state] {
    const bool check = !state->no_check_files;
  calib::Sequence sequence;
  if (!state->colmap.empty()) {
    calib::ColmapImportOptions options;
    options.image_dir = state->images;
    options.check_files = check;
    sequence = Library().import_colmap(state->colmap, options);
  } else if (!state->nerf.empty()) {
    sequence = Library().import_nerf(state->nerf, {.check_files = check});
  } else if (!state->opencv.empty()) {
    if (state->poses.empty()) throw InputError("--opencv needs --poses POSES.json");
    sequence = Library().import_opencv(state->opencv, state->poses, {.check_files = check});
  } else {
    throw InputError("import: give one of --colmap DIR, --nerf FILE, --opencv FILE --poses FILE");
  }
  Library().save_sequence(sequence, state->output);
});
}  // namespace

void AddCheckerboardCommand(CLI::App& calib) {
  struct Board {
    calib::CheckerboardOptions options;
    std::vector<std::string> images;
    std::string board = "9x6";
    fs::path output;
    bool quiet = false;
  };
  auto* state = Keep(Board());
  auto& o = state->options;
  CLI::App* cmd =
      calib.add_subcommand("checkerboard", "Calibrate intrinsics from checkerboard images");
  cmd->add_option("--images", state->images, "Images or quoted glob patterns ('data/left*.jpg')")
      ->required();
  cmd->add_option("--board", state->board, "Inner corners WxH")->capture_default_str();
  cmd->add_option("--square", o.square_size, "Square size [m]")->capture_default_str();
  cmd->add_option("--distortion-terms", o.distortion_terms,
                  "4 (k1 k2 p1 p2), 5 (+k3) or 8 (rational)")
      ->capture_default_str();
  cmd->add_option("--fix-aspect-ratio", o.aspect_ratio,
                  "Fix fx/fy to this ratio (CALIB_FIX_ASPECT_RATIO)");
  cmd->add_flag("--zero-tangential", o.zero_tangential, "CALIB_ZERO_TANGENT_DIST");
  cmd->add_flag("--fix-principal-point", o.fix_principal_point, "CALIB_FIX_PRINCIPAL_POINT");
  cmd->add_option("--subpixel-window", o.subpixel_window, "cornerSubPix half window [px]")
      ->capture_default_str();
  cmd->add_option("--max-view-rms", o.max_view_rms_px,
                  "Reject views above this RMS [px] and recalibrate (0 = keep all)")
      ->capture_default_str();
  cmd->add_option("-o,--output", state->output,
                  "cam.json (sequence of the views) or cam.yml/.yaml/.xml")
      ->required();
  const CommonOptions& common = AddCommonOptions(*cmd);
  cmd->callback([state, &common, cmd] {
    Board& s = *state;
    const size_t x = s.board.find_first_of("xX");
    int w = 0, h = 0;
    try {
      if (x == std::string::npos) throw std::invalid_argument("no x");
      size_t used_w = 0, used_h = 0;
      w = std::stoi(s.board.substr(0, x), &used_w);
      h = std::stoi(s.board.substr(x + 1), &used_h);
      if (used_w != x || used_h != s.board.size() - x - 1) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw InputError("--board: expected WxH inner corners such as 9x6, got \"" + s.board + "\"");
    }
    s.options.board_width = w;
    s.options.board_height = h;
    s.options.fix_aspect_ratio = cmd->count("--fix-aspect-ratio") > 0;
    s.options.images = Library().expand_image_patterns(s.images);
    const calib::CheckerboardResult result = Library().calibrate_checkerboard(s.options);
    Library().write_calibration(result, s.options, s.output);
    if (!common.quiet) std::cerr << Library().calibration_report(result);
  });
}

void AddCalibCommand(CLI::App& app) {
  app.require_subcommand(1);
  AddPathCommands(app);
  AddImportCommand(app);
  AddCheckerboardCommand(app);
  AddShowCommand(app);
}

const bool registered = RegisterCommand(
    {"calib", "Cameras: paths, import (COLMAP, NeRF, OpenCV), checkerboard calibration, show",
     &AddCalibCommand});

}  // namespace rayspace::cli
}  // namespace rayspace::cli

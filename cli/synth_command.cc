// `rayspace synth flight|turntable`: render a synthetic sequence (scene/synth.h).
#include <string>
#include <vector>

#include "base/error.h"
#include "cli/command.h"
#include "cli/image_options.h"
#include "cli/library.h"
#include "scene/synth.h"

namespace rayspace::cli {
namespace {

void AddOutputOptions(CLI::App& app, scene::SynthOutputOptions& output, uint64_t& seed,
                      std::string& scene_name) {
  app.add_option("--scene", scene_name,
                 "Built-in scene (city, teapot, figure, turntable) or an .obj file")
      ->capture_default_str();
  app.add_option("--seed", seed, "Seed of the procedural scene")
      ->check(kUint64)
      ->capture_default_str();
  app.add_option("-o,--output", output.directory, "Output directory")->required();
  app.add_option("-s,--supersampling", output.supersampling, "Samples per pixel per axis (1-16)")
      ->capture_default_str();
  app.add_flag("--force", output.force, "Write into a non-empty output directory");
}

Eigen::Vector2d Vec2(const std::vector<double>& v) { return {v[0], v[1]}; }
Eigen::Vector3d Vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

void AddFlight(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "flight",
      "Fly over a scene (default: the procedural city) and render images, depth "
      "maps and views.json");
  auto* options = Keep(scene::FlightSynthOptions());
  auto* from = Keep(std::vector<double>{options->path.from.x(), options->path.from.y()});
  auto* to = Keep(std::vector<double>{options->path.to.x(), options->path.to.y()});
  auto* arc_center = Keep(std::vector<double>{0, 0});
  auto* waypoints = Keep(std::vector<double>());
  auto* shape = Keep(std::string("line"));
  AddOutputOptions(*app, options->output, options->seed, options->scene);
  calib::FlightPathOptions& path = options->path;
  app->add_option("--shape", *shape, "Path shape: line, arc or waypoints")
      ->check(CLI::IsMember({"line", "arc", "waypoints"}))
      ->capture_default_str();
  app->add_option("--from", *from, "Line start X Y (m)")->expected(2)->capture_default_str();
  app->add_option("--to", *to, "Line end X Y (m)")->expected(2)->capture_default_str();
  app->add_option("--altitude", path.altitude, "Altitude of line and arc (m)")
      ->capture_default_str();
  app->add_option("--arc-center", *arc_center, "Arc centre X Y (m)")
      ->expected(2)
      ->capture_default_str();
  app->add_option("--arc-radius", path.arc_radius, "Arc radius (m)")->capture_default_str();
  app->add_option("--arc-start", path.arc_start_deg, "Arc start angle (deg)")
      ->capture_default_str();
  app->add_option("--arc-end", path.arc_end_deg, "Arc end angle (deg)")->capture_default_str();
  app->add_option("--waypoints", *waypoints, "Waypoints X1 Y1 Z1 X2 Y2 Z2 ... (m)");
  app->add_option("--frames", path.frame_count, "Number of frames (0: use --spacing)")
      ->capture_default_str();
  app->add_option("--spacing", path.spacing, "Frame spacing along the path (m)")
      ->capture_default_str();
  app->add_option("--pitch", path.pitch_deg, "Tilt below the horizon (deg, 90 = nadir)")
      ->capture_default_str();
  app->add_option("--heading-offset", path.heading_offset_deg,
                  "View direction relative to the travel direction (deg, +90 = left)")
      ->capture_default_str();
  AddImageOptions(*app, path.image);
  AddCommonOptions(*app);
  app->callback([=] {
    calib::FlightPathOptions& path = options->path;
    path.from = Vec2(*from);
    path.to = Vec2(*to);
    path.arc_center = Vec2(*arc_center);
    path.shape = *shape == "arc"         ? calib::FlightShape::kArc
                 : *shape == "waypoints" ? calib::FlightShape::kWaypoints
                                         : calib::FlightShape::kLine;
    if (waypoints->size() % 3 != 0) {
      throw InputError("--waypoints: expected X Y Z triples, got " +
                       std::to_string(waypoints->size()) + " numbers");
    }
    path.waypoints.clear();
    for (size_t i = 0; i < waypoints->size(); i += 3) {
      path.waypoints.push_back(Vec3({(*waypoints)[i], (*waypoints)[i + 1], (*waypoints)[i + 2]}));
    }
    Library().synthesize_flight(*options);
  });
}

void AddTurntable(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand(
      "turntable",
      "Circle an object (default: the teapot) and render images, depth maps and "
      "views.json");
  auto* options = Keep(scene::TurntableSynthOptions());
  calib::TurntableOptions& path = options->path;
  // Defaults framing the ~1 m built-in objects.
  path.radius = 3.5;
  path.image.horizontal_fov_deg = 40;
  auto* center = Keep(std::vector<double>{0, 0, 0});
  auto* axis = Keep(std::vector<double>{0, 0, 1});
  AddOutputOptions(*app, options->output, options->seed, options->scene);
  app->add_option("--center", *center, "Turntable centre X Y Z (m)")
      ->expected(3)
      ->capture_default_str();
  app->add_option("--axis", *axis, "Rotation axis X Y Z")->expected(3)->capture_default_str();
  app->add_option("--radius", path.radius, "Camera distance from the axis (m)")
      ->capture_default_str();
  app->add_option("--elevation", path.elevation_deg, "Elevation above the turntable plane (deg)")
      ->capture_default_str();
  app->add_option("--start", path.start_deg, "Start angle (deg)")->capture_default_str();
  app->add_option("--end", path.end_deg, "End angle (deg)")->capture_default_str();
  app->add_option("--frames", path.frame_count, "Number of frames")->capture_default_str();
  AddImageOptions(*app, path.image);
  AddCommonOptions(*app);
  app->callback([=] {
    calib::TurntableOptions& path = options->path;
    path.center = Vec3(*center);
    path.axis = Vec3(*axis);
    Library().synthesize_turntable(*options);
  });
}

void Add(CLI::App& app) {
  app.require_subcommand(1);
  AddFlight(app);
  AddTurntable(app);
}

const bool registered = RegisterCommand(
    {"synth", "Render synthetic sequences (images, depth maps, views.json) from 3D scenes", &Add});

}  // namespace
}  // namespace rayspace::cli

// A flight that rayspace did not render: POV-Ray (an independent ray tracer)
// renders the views of a diagonal flight over textured flat ground, the cameras
// are handed over as a COLMAP text model (cameras, images and the sparse points
// of the ground) in a world frame that is neither z-up nor through the origin,
// and `layout panorama` + render must find the ground, cover the output and
// match the exact colour of every pixel's ray on it.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "apps/layout_generators.h"
#include "calib/colmap.h"
#include "calib/sequence.h"
#include "flight_fixture.h"
#include "mosaic/io/layout_json.h"

namespace rayspace::apps {
namespace {

using namespace testing;

constexpr int kImageWidth = 160, kImageHeight = 120;
constexpr double kFocalPx = 100, kGroundZ = 3, kHeightAboveGround = 40;

bool HavePovray() { return std::system("command -v povray > /dev/null 2>&1") == 0; }

// The text of a log file (empty if there is none).
std::string ReadLog(const fs::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// POV-Ray is left-handed with y up: scene point (X, Y, Z) is POV's <X, Z, Y>.
std::string Pov(const Eigen::Vector3d& v) {
  char text[128];
  std::snprintf(text, sizeof(text), "<%.17g, %.17g, %.17g>", v.x(), v.z(), v.y());
  return text;
}

// The ground Z = kGroundZ with GroundColor(X, Y) as its emitted colour (no
// lighting), seen by a camera at `centre` whose image x runs along `x_axis`,
// image y along `y_axis`, looking along `optical`. POV-Ray's ray through pixel
// (i, j) is direction + ((i + 0.5) / W - 0.5) right + (0.5 - (j + 0.5) / H) up:
// rayspace's pinhole with the principal point in the image's middle.
std::string PovScene(const Eigen::Vector3d& centre, const Eigen::Vector3d& x_axis,
                     const Eigen::Vector3d& y_axis, const Eigen::Vector3d& optical) {
  return "#version 3.7;\n"
         "global_settings { assumed_gamma 1.0 ambient_light rgb 1 }\n"
         "#declare Fr = function(a, b) { 0.5 + 0.35 * sin(0.45 * a + 0.1 * b) }\n"
         "#declare Fg = function(a, b) { 0.5 + 0.35 * cos(0.35 * b - 0.2 * a) }\n"
         "#declare Fb = function(a, b) { 0.5 + 0.25 * sin(0.3 * (a + b)) }\n"
         "plane { y, " +
         std::to_string(kGroundZ) +
         "\n"
         "  texture {\n"
         "    pigment { average pigment_map {\n"
         "      [1 function { Fr(x, z) } color_map { [0 rgb 0] [1 rgb <3, 0, 0>] }]\n"
         "      [1 function { Fg(x, z) } color_map { [0 rgb 0] [1 rgb <0, 3, 0>] }]\n"
         "      [1 function { Fb(x, z) } color_map { [0 rgb 0] [1 rgb <0, 0, 3>] }] } }\n"
         "    finish { ambient 1 diffuse 0 }\n"
         "  }\n"
         "}\n"
         "camera { perspective\n"
         "  location " +
         Pov(centre) + "\n  direction " + Pov(optical) + "\n  right " +
         Pov(x_axis * (kImageWidth / kFocalPx)) + "\n  up " +
         Pov(-y_axis * (kImageHeight / kFocalPx)) + "\n}\n";
}

void Write(const fs::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
  ASSERT_TRUE(out.good()) << file;
}

TEST(PovrayFlight, ColmapImportOfAPovrayFlightRendersAsAPanoramaOfTheGround) {
  if (!HavePovray())
    GTEST_SKIP() << "povray is not installed (scripts/install-deps.sh installs it)";
  const fs::path dir = TempDir("povray_flight");
  fs::create_directories(dir / "images");
  fs::create_directories(dir / "sparse");

  // The COLMAP world: the scene turned 35 degrees about an oblique axis and moved.
  const Eigen::Matrix3d world_from_scene =
      Eigen::AngleAxisd(35 * M_PI / 180, Eigen::Vector3d(1, 2, 0.5).normalized()).matrix();
  const Eigen::Vector3d world_offset(120, -40, 7);
  World world{world_from_scene * Eigen::Vector3d::UnitZ(),
              world_from_scene * Eigen::Vector3d::UnitX(),
              world_from_scene * Eigen::Vector3d::UnitY()};
  world.offset = world_from_scene * Eigen::Vector3d(0, 0, kGroundZ) + world_offset;

  // 12 nadir views 4 m apart along a track 30 degrees off the scene's X axis.
  const double heading = 30 * M_PI / 180;
  const Eigen::Vector3d along(std::cos(heading), std::sin(heading), 0);
  const Eigen::Vector3d across = Eigen::Vector3d::UnitZ().cross(along);
  const Eigen::Vector3d optical = -Eigen::Vector3d::UnitZ();
  std::string images_txt;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector3d centre =
        Eigen::Vector3d(5, -2, kGroundZ + kHeightAboveGround) + 4.0 * i * along;
    char name[32];
    std::snprintf(name, sizeof(name), "shot_%02d.png", i);
    const fs::path pov = dir / (std::string(name) + ".pov");
    Write(pov, PovScene(centre, along, -across, optical));
    const fs::path log = dir / (std::string(name) + ".log");
    const std::string command = "povray +I'" + pov.string() + "' +O'" +
                                (dir / "images" / name).string() + "' +W" +
                                std::to_string(kImageWidth) + " +H" + std::to_string(kImageHeight) +
                                " -D -V -GA +FN8 File_Gamma=1.0 > '" + log.string() + "' 2>&1";
    // POV-Ray (an external renderer) has failed once in many runs on a loaded
    // machine without a message we kept: one more try, then its own output.
    if (std::system(command.c_str()) != 0) {
      std::fprintf(stderr, "povray failed once, again: %s\n", command.c_str());
      ASSERT_EQ(std::system(command.c_str()), 0) << command << "\n" << ReadLog(log);
    }

    // COLMAP's cam_from_world of that camera (camera x, y, z = image x, image y, optical).
    Eigen::Matrix3d scene_from_cam;
    scene_from_cam << along, -across, optical;
    const Eigen::Matrix3d cam_from_world = (world_from_scene * scene_from_cam).transpose();
    const Eigen::Vector3d t = -cam_from_world * (world_from_scene * centre + world_offset);
    const Eigen::Quaterniond q(cam_from_world);
    char line[512];
    std::snprintf(line, sizeof(line), "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g 1 %s\n\n",
                  i + 1, q.w(), q.x(), q.y(), q.z(), t.x(), t.y(), t.z(), name);
    images_txt += line;
  }
  Write(dir / "sparse" / "cameras.txt",
        "# Camera list with one line of data per camera:\n"
        "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n1 PINHOLE " +
            std::to_string(kImageWidth) + " " + std::to_string(kImageHeight) + " " +
            std::to_string(kFocalPx) + " " + std::to_string(kFocalPx) + " " +
            std::to_string(kImageWidth / 2.0) + " " + std::to_string(kImageHeight / 2.0) + "\n");
  Write(dir / "sparse" / "images.txt", images_txt);
  // The model's sparse points: ground points under the flight, a few centimetres
  // off as triangulated points are.
  std::string points_txt;
  for (int i = 0; i < 400; ++i) {
    const double a = std::fmod(i * 7.31, 64) - 10, b = std::fmod(i * 3.77, 40) - 20;
    const double noise = 0.02 * std::sin(i * 1.7);
    const Eigen::Vector3d p =
        world_from_scene * (Eigen::Vector3d(5, -2, kGroundZ + noise) + a * along + b * across) +
        world_offset;
    char line[256];
    std::snprintf(line, sizeof(line), "%d %.17g %.17g %.17g 128 128 128 0.5 1 0\n", i + 1, p.x(),
                  p.y(), p.z());
    points_txt += line;
  }
  Write(dir / "sparse" / "points3D.txt", points_txt);

  calib::ColmapImportOptions import;
  import.image_dir = dir / "images";
  calib::SaveSequence(calib::ImportColmap(dir / "sparse", import), dir / "views.json");

  for (const Transition transition : {Transition::kBlend, Transition::kPushbroom}) {
    SCOPED_TRACE(transition == Transition::kBlend ? "blend" : "pushbroom");
    PanoramaOptions options;
    options.transition = transition;
    options.cell_px = 8;
    const GeneratedLayout generated = MakePanoramaLayout(dir / "views.json", options);
    EXPECT_EQ(generated.summary["plane"]["source"], "sparse_points");
    EXPECT_GE(generated.summary["keys"].size(), 2u);
    mosaic::SaveLayout(generated.layout, dir / "layout.json");
    const Measured m = RenderAndMeasure(dir, world, dir / "layout.json");
    EXPECT_GE(m.covered, 0.99);
    EXPECT_EQ(m.wrong_rays, 0);
    EXPECT_GE(m.psnr_db, 45);
    EXPECT_TRUE(m.result.tiling.violations.empty());
    std::printf("povray flight, %s: %.4f covered, %.2f dB\n",
                transition == Transition::kBlend ? "blend" : "pushbroom", m.covered, m.psnr_db);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::apps

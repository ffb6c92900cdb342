// Every command against bad input: exit code 2, exactly one `rayspace: error:`
// line on stderr (no library chatter, no CLI11 two-line format), and nothing new,
// changed or removed anywhere in the working folder (pre-existing outputs kept
// byte for byte, no temporaries left).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/cli/cli_test_util.h"
#include "tests/png_header.h"

namespace rayspace::cli {
namespace {

using testing::fs::path;
namespace fs = std::filesystem;

constexpr const char* kBoardImage = "/usr/share/doc/opencv-doc/examples/data/left01.jpg";

// A PNG whose header claims 60000 x 60000 pixels (and has no pixel data).
std::string HugePngHeader() { return test_support::PngHeaderOnly(60000, 60000); }

// `text` with every `from` replaced by `to` (at least one).
std::string Replace(std::string text, const std::string& from, const std::string& to) {
  EXPECT_NE(text.find(from), std::string::npos) << from;
  for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

// The working folder: inputs in in/, earlier outputs in out/ that must survive.
void MakeInputs(const path& work, const path& logs) {
  const testing::Run made = testing::Rayspace(
      work, logs, "calib path flight --frames 2 --width 64 --height 48 -q -o in/views.json");
  ASSERT_EQ(made.code, 0) << made.err;
  const std::string views = testing::ReadFile(work / "in/views.json");
  testing::WriteFile(work / "in/wide.json",
                     Replace(views, "\"width\": 64", "\"width\": 4294967456"));
  testing::WriteFile(work / "in/deep.json", std::string(100000, '[') + std::string(100000, ']'));
  testing::WriteFile(work / "in/deep.yml", "%YAML:1.0\n---\na: " + std::string(100000, '[') + "\n");
  testing::WriteFile(work / "in/cam.yml",
                     "%YAML:1.0\n---\nimage_width: 64\nimage_height: 48\n"
                     "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
                     "   data: [ 50., 0., 32., 0., 50., 24., 0., 0., 1. ]\n");
  // OpenCV allocates a matrix header's rows x cols before it reads the data.
  testing::WriteFile(work / "in/big_matrix.yml",
                     "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n"
                     "   cols: 2147483647\n   dt: d\n"
                     "   data: [ 50., 0., 32., 0., 50., 24., 0., 0., 1. ]\n");
  testing::WriteFile(work / "in/poses.json",
                     "{\"poses\": [{\"image\": \"a.png\", \"rvec\": [1e308, 1e308, 1e308], "
                     "\"tvec\": [0, 0, 1]}]}");
  testing::WriteFile(work / "in/nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  testing::WriteFile(work / "in/abc.obj", "v abc 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  testing::WriteFile(work / "in/huge.png", HugePngHeader());
  // A texture cut short: libpng's own messages must not reach stderr.
  testing::WriteFile(work / "in/cut.png", HugePngHeader().substr(0, 20));
  testing::WriteFile(work / "in/cut.obj",
                     "mtllib cut.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                     "usemtl a\nf 1/1 2/2 3/3\n");
  testing::WriteFile(work / "in/cut.mtl", "newmtl a\nKd 1 1 1\nmap_Kd cut.png\n");
  testing::WriteFile(work / "in/huge_view.json",
                     Replace(views, "images/000000.png", "../in/huge.png"));
  testing::WriteFile(work / "in/glc.json",
                     testing::ReadFile(path(RAYSPACE_SOURCE_DIR) / "examples/glc/pinhole.json"));
  testing::WriteFile(work / "in/wide_layout.json",
                     "{\"version\": 1, \"sequence\": \"views.json\", \"output\": "
                     "{\"width\": 4294967456, \"height\": 10}, \"fragments\": []}");
  testing::WriteFile(work / "in/huge_layout.json",
                     "{\"version\": 1, \"sequence\": \"views.json\", \"output\": "
                     "{\"width\": 1000000, \"height\": 1000000}, \"fragments\": []}");
  testing::WriteFile(work / "in/fine_layout.json",
                     "{\"version\": 1, \"sequence\": \"views.json\", \"output\": "
                     "{\"width\": 100000, \"height\": 10000}, \"mesh\": {\"cell_px\": 1}, "
                     "\"fragments\": []}");
  // Layouts that ray trace a 3D model (a camera fragment; fx replaced to break it).
  const std::string camera =
      "{\"source\": {\"camera\": {\"width\": 64, \"height\": 48, \"intrinsics\": "
      "{\"fx\": 50, \"fy\": 50, \"cx\": 31.5, \"cy\": 23.5}, \"look_at\": "
      "{\"center\": [3, 0, 1], \"target\": [0, 0, 0]}}}}";
  const auto model_layout = [&](const std::string& radiance, const std::string& fragment) {
    return "{\"version\": 1, \"output\": {\"width\": 64, \"height\": 48}, \"radiance\": " +
           radiance + ", \"fragments\": [" + fragment + "]}";
  };
  testing::WriteFile(work / "in/nan_model.json", model_layout("{\"model\": \"nan.obj\"}", camera));
  testing::WriteFile(work / "in/no_such_builtin.json",
                     model_layout("{\"builtin\": \"teapotx\"}", camera));
  testing::WriteFile(
      work / "in/bad_camera.json",
      model_layout("{\"builtin\": \"teapot\"}", Replace(camera, "\"fx\": 50", "\"fx\": -5")));
  testing::WriteFile(work / "in/model_and_sequence.json",
                     Replace(model_layout("{\"builtin\": \"teapot\"}", camera), "\"version\": 1,",
                             "\"version\": 1, \"sequence\": \"views.json\","));
  testing::WriteFile(work / "in/teapot.json", model_layout("{\"builtin\": \"teapot\"}", camera));
  testing::WriteFile(work / "out/views.json", "earlier views\n");
  testing::WriteFile(work / "out/plot.png", "earlier plot\n");
  testing::WriteFile(work / "out/classes.json", "earlier classes\n");
  testing::WriteFile(work / "out/cam.yml", "earlier calibration\n");
  fs::create_directories(work / "out/folder.json");
  fs::create_directories(work / "out/folder.png");
}

struct Case {
  const char* what;
  std::string args;
};

std::vector<Case> Cases() {
  const std::string board = std::string("--images '") + kBoardImage + "' ";
  return {
      // CLI11's own errors, one line.
      {"unknown option", "--no-such-option"},
      {"unknown subcommand", "frobnicate"},
      {"missing required option", "calib path flight"},
      {"not a number", "calib path flight --frames abc -o out/views.json"},
      {"int option above 2^31", "calib path flight --width 4294967456 -o out/views.json"},
      // Limits.
      {"frames above the limit", "calib path flight --frames 2000000000 -o out/views.json"},
      {"width above the limit", "calib path flight --width 100000 -o out/views.json"},
      {"turntable without frames", "calib path turntable --frames 0 -o out/views.json"},
      {"huge plot panel", "calib show in/views.json --plot out/plot.png --panel-size 200000"},
      // Outputs that are folders.
      {"output is a folder", "calib path flight --frames 3 -o out/folder.json"},
      {"plot is a folder", "calib show in/views.json --plot out/folder.png"},
      {"classify output is a folder", "glc classify in/glc.json -o out/folder.json"},
      // Parsers.
      {"deep JSON sequence", "calib show in/deep.json"},
      {"wide integer in a sequence", "calib show in/wide.json"},
      {"header claims 60000^2", "calib show --check-files in/huge_view.json"},
      {"deep JSON classify", "glc classify in/deep.json -o out/classes.json"},
      {"deep JSON transforms", "calib import --nerf in/deep.json -o out/views.json"},
      {"deep OpenCV YAML",
       "calib import --opencv in/deep.yml --poses in/poses.json -o out/views.json"},
      {"OpenCV matrix claiming 2^31 columns",
       "calib import --opencv in/big_matrix.yml --poses in/poses.json --no-check-files "
       "-o out/views.json"},
      {"rvec 1e308",
       "calib import --opencv in/cam.yml --poses in/poses.json --no-check-files "
       "-o out/views.json"},
      {"no COLMAP model", "calib import --colmap in -o out/views.json"},
      {"deep layout", "render in/deep.json -o out/plot.png"},
      {"wide layout", "render in/wide_layout.json -o out/plot.png"},
      {"output of 10^12 pixels", "render in/huge_layout.json -o out/plot.png"},
      {"mesh of 10^9 cells", "render in/fine_layout.json -o out/plot.png"},
      {"deep animation spec", "animate in/deep.json -o out/animation"},
      {"model: OBJ that does not parse", "render in/nan_model.json -o out/plot.png"},
      {"model: unknown built-in scene", "render in/no_such_builtin.json -o out/plot.png"},
      {"model: camera fragment with fx < 0", "render in/bad_camera.json -o out/plot.png"},
      {"model and sequence", "render in/model_and_sequence.json -o out/plot.png"},
      {"render: unknown interpolation",
       "render in/teapot.json --interpolation nearest -o out/plot.png"},
      {"render: interpolation for a 3D model",
       "render in/teapot.json --interpolation bicubic -o out/plot.png"},
      {"render: unknown minification",
       "render in/teapot.json --minification trilinear -o out/plot.png"},
      {"render: minification for a 3D model",
       "render in/teapot.json --minification none -o out/plot.png"},
      // Checkerboard options OpenCV would throw on.
      {"subpixel window larger than the image", board + "--subpixel-window 100000 -o out/cam.yml"},
      {"board larger than any image", board + "--board 5000x5000 -o out/cam.yml"},
      {"infinite aspect ratio", board + "--fix-aspect-ratio inf -o out/cam.yml"},
      // synth: rejected before any folder exists.
      {"synth: NaN vertex", "synth turntable --scene in/nan.obj -o out/synth"},
      {"synth: abc vertex", "synth turntable --scene in/abc.obj -o out/synth"},
      {"synth: truncated PNG texture", "synth turntable --scene in/cut.obj -o out/synth"},
      {"synth: negative seed", "synth flight --seed -1 -o out/synth"},
      {"synth: seed above 2^64", "synth flight --seed 18446744073709551617 -o out/synth"},
      {"synth: width above the limit", "synth flight --width 100000 -o out/synth"},
      {"synth: frames above the limit", "synth flight --frames 2000000000 -o out/synth"},
      {"demo: negative seed", "demo --seed -1 -o out/demo"},
      {"demo: seed above 2^64", "demo --seed 99999999999999999999 -o out/demo"},
      {"demo: width above 2^31", "demo --width 4294967456 -o out/demo"},
  };
}

TEST(BadInput, EveryCommandExitsTwoWithOneLineAndTouchesNothing) {
  testing::TempDir dir;
  const path work = dir / "work", logs = dir / "logs";
  fs::create_directories(work);
  MakeInputs(work, logs);
  const auto before = testing::Snapshot(work);
  for (const Case& c : Cases()) {
    SCOPED_TRACE(std::string(c.what) + ": rayspace " + c.args);
    const testing::Run run = testing::Rayspace(work, logs, c.args);
    EXPECT_EQ(run.code, 2) << run.err;
    EXPECT_EQ(testing::LineCount(run.err), 1) << run.err;
    EXPECT_EQ(run.err.rfind("rayspace: error: ", 0), 0u) << run.err;
    EXPECT_EQ(testing::Difference(before, testing::Snapshot(work)), "");
  }
}

}  // namespace
}  // namespace rayspace::cli

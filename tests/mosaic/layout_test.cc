// Layout files: the examples parse, save/load round trips, and every bad layout
// is an InputError naming the file and the field (and, through the CLI, exit
// code 2 with nothing written).
#include "mosaic/layout.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <sys/wait.h>
#include <cstdlib>
#include <fstream>

#include "base/error.h"
#include "calib/camera.h"
#include "calib/sequence.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "mosaic/io/layout_json.h"
#include "mosaic/ray_mesh.h"
#include "tests/mosaic/test_doubles.h"

namespace rayspace::mosaic {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("rayspace_layout_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

// A valid layout with `fragment` as its only fragment.
std::string LayoutText(const std::string& fragment,
                       const std::string& output = R"({"width": 64, "height": 48})") {
  return R"({"version": 1, "sequence": "seq/views.json", "output": )" + output +
         R"(, "mesh": {"cell_px": 8}, "fragments": [)" + fragment + "]}";
}

// Expects LoadLayout to throw an InputError whose message contains the file name
// and every one of `parts`.
void ExpectBad(const std::string& text, const std::vector<std::string>& parts) {
  const fs::path dir = TempDir("bad");
  const fs::path file = dir / "bad_layout.json";
  WriteText(file, text);
  try {
    LoadLayout(file);
    ADD_FAILURE() << "no error for " << text;
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("bad_layout.json"), std::string::npos) << message;
    for (const auto& part : parts) EXPECT_NE(message.find(part), std::string::npos) << message;
  }
}

TEST(Layout, ExamplesParse) {
  int count = 0;
  for (const auto& entry :
       fs::directory_iterator(fs::path(RAYSPACE_SOURCE_DIR) / "examples/layouts")) {
    if (entry.path().extension() != ".json") continue;
    const Layout layout = LoadLayout(entry.path());
    EXPECT_GT(layout.width, 0);
    EXPECT_FALSE(layout.fragments.empty());
    EXPECT_TRUE(layout.sequence.is_absolute());
    ++count;
  }
  EXPECT_GE(count, 3);
}

TEST(Layout, ModelExamplesParse) {
  int count = 0;
  for (const auto& entry :
       fs::directory_iterator(fs::path(RAYSPACE_SOURCE_DIR) / "examples/models")) {
    if (entry.path().extension() != ".json") continue;
    const Layout layout = LoadLayout(entry.path());
    ASSERT_TRUE(layout.radiance.model.has_value()) << entry.path();
    EXPECT_TRUE(layout.sequence.empty());
    if (!layout.radiance.model->obj.empty()) {
      EXPECT_TRUE(fs::is_regular_file(layout.radiance.model->obj));
    }
    ++count;
  }
  EXPECT_GE(count, 2);
}

TEST(Layout, ParsesEveryFieldAndRoundTrips) {
  const fs::path dir = TempDir("roundtrip");
  WriteText(dir / "a.json", R"({
    "version": 1, "sequence": "seq/views.json",
    "output": {"width": 300, "height": 200}, "mesh": {"cell_px": 12},
    "frame": {"origin": [0, 0, 80], "normal": [0, 0, -2], "spacing": 80},
    "radiance": {"proxy": "plane", "plane_z": 1.5, "views": 3},
    "uncovered": [0.1, 0.2, 0.3], "supersampling": 2,
    "fragments": [
      {"name": "k", "source": {"view": "0003"}, "crop": [[0, 0], [10, 0], [5, 8]],
       "placement": {"translate": [5, 6], "rotate_deg": 30, "scale": [2, 0.5]}},
      {"source": {"pushbroom": {"from_view": "0", "to_view": "9", "size": [100, 50],
                                 "focal_px": 300}},
       "placement": {"matrix": [[1, 0.2, 3], [0, 1, 4]]}},
      {"source": {"xslit": {"from_view": "0", "to_view": "9", "size": [100, 50],
                            "second_slit_distance": -40}}},
      {"source": {"glc": {"size": [20, 20], "generators": [
        {"pixel": [0, 0], "origin": [0, 0, 0], "direction": [0, 0, 1]},
        {"pixel": [19, 0], "origin": [1, 0, 0], "direction": [0, 0, 1]},
        {"pixel": [0, 19], "origin": [0, 1, 0], "direction": [0.1, 0, 1]}]}}}]})");
  const Layout a = LoadLayout(dir / "a.json");
  EXPECT_EQ(a.sequence, (dir / "seq/views.json").lexically_normal());
  EXPECT_EQ(a.width, 300);
  EXPECT_EQ(a.cell_px, 12);
  ASSERT_TRUE(a.frame.has_value());
  EXPECT_EQ(a.frame->spacing, 80);
  EXPECT_EQ(a.radiance.proxy, ProxyChoice::kPlane);
  EXPECT_EQ(a.radiance.views, 3);
  EXPECT_FALSE(a.uncovered_transparent);
  EXPECT_EQ(a.supersampling, 2);
  ASSERT_EQ(a.fragments.size(), 4u);
  EXPECT_EQ(a.fragments[0].name, "k");
  EXPECT_EQ(a.fragments[1].name, "fragment1");
  EXPECT_EQ(a.fragments[1].kind, FragmentKind::kPushbroom);
  EXPECT_EQ(a.fragments[2].kind, FragmentKind::kXslit);
  EXPECT_EQ(a.fragments[2].second_slit_distance, -40);
  EXPECT_EQ(a.fragments[3].kind, FragmentKind::kGlc);
  // translate + R(30) diag(2, 0.5) p
  const Eigen::Vector2d p(1, 1);
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  const Eigen::Vector2d expected(5 + c * 2 - s * 0.5, 6 + s * 2 + c * 0.5);
  EXPECT_NEAR((a.fragments[0].output_from_fragment * p - expected).norm(), 0, 1e-12);
  EXPECT_NEAR((a.fragments[1].output_from_fragment * p - Eigen::Vector2d(4.2, 5)).norm(), 0, 1e-12);

  SaveLayout(a, dir / "sub" / "b.json");
  const Layout b = LoadLayout(dir / "sub" / "b.json");
  EXPECT_EQ(b.sequence, a.sequence);
  EXPECT_EQ(LayoutToJson(a, dir), LayoutToJson(b, dir));
}

// `plain` (LayoutText) with radiance.`field` = `bad` (JSON): an InputError of one
// line naming the file and the field.
void ExpectBadRadianceField(const fs::path& dir, const std::string& plain, const std::string& field,
                            const std::string& bad) {
  std::string text = plain;
  text.replace(text.find(R"("mesh")"), 0, R"("radiance": {")" + field + R"(": )" + bad + "}, ");
  WriteText(dir / "bad_layout.json", text);
  try {
    LoadLayout(dir / "bad_layout.json");
    ADD_FAILURE() << "no error for " << field << " = " << bad;
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("bad_layout.json"), std::string::npos) << message;
    EXPECT_NE(message.find("radiance." + field), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

// radiance.interpolation: each kernel by name, written back only when not the
// default (bilinear), so layouts without the field read and write unchanged.
TEST(Layout, InterpolationParsesAndRoundTrips) {
  const fs::path dir = TempDir("interpolation");
  const std::string view = R"({"source": {"view": "0000"}})";
  const std::string plain = LayoutText(view);
  WriteText(dir / "plain.json", plain);
  const Layout a = LoadLayout(dir / "plain.json");
  EXPECT_EQ(a.radiance.interpolation, scene::Interpolation::kBilinear);
  EXPECT_FALSE(LayoutToJson(a, dir).at("radiance").contains("interpolation"));
  for (const auto& [name, kernel] : {std::pair{"bilinear", scene::Interpolation::kBilinear},
                                     std::pair{"bicubic", scene::Interpolation::kBicubic},
                                     std::pair{"lanczos3", scene::Interpolation::kLanczos3}}) {
    std::string text = plain;
    text.replace(text.find(R"("mesh")"), 0,
                 std::string(R"("radiance": {"interpolation": ")") + name + R"("}, )");
    WriteText(dir / "k.json", text);
    const Layout b = LoadLayout(dir / "k.json");
    EXPECT_EQ(b.radiance.interpolation, kernel) << name;
    SaveLayout(b, dir / "k2.json");
    EXPECT_EQ(LoadLayout(dir / "k2.json").radiance.interpolation, kernel) << name;
    EXPECT_EQ(LayoutToJson(b, dir).at("radiance").contains("interpolation"),
              kernel != scene::Interpolation::kBilinear)
        << name;
  }
  // A bad kernel: one line naming the file and the field.
  for (const char* bad : {R"("nearest")", "3", R"("")"}) {
    ExpectBadRadianceField(dir, plain, "interpolation", bad);
  }
  ExpectBad(R"({"version": 1, "output": {"width": 64, "height": 48},
              "radiance": {"builtin": "teapot", "interpolation": "bicubic"}, "fragments": []})",
            {"radiance.interpolation", "a 3D model is ray traced"});
}

TEST(Layout, SamplingPlanesParseAndRoundTrip) {
  const fs::path dir = TempDir("sampling_planes");
  const std::string plain = LayoutText(R"({"source": {"view": "0000"}})");
  WriteText(dir / "plain.json", plain);
  const Layout off = LoadLayout(dir / "plain.json");
  EXPECT_FALSE(off.sampling_planes);
  // Off is the default and is not written, so existing layouts write back unchanged.
  EXPECT_FALSE(LayoutToJson(off, dir).contains("sampling_planes"));
  for (const bool on : {true, false}) {
    std::string text = plain;
    text.replace(text.find(R"("mesh")"), 0,
                 std::string(R"("sampling_planes": )") + (on ? "true" : "false") + ", ");
    WriteText(dir / "p.json", text);
    const Layout layout = LoadLayout(dir / "p.json");
    EXPECT_EQ(layout.sampling_planes, on);
    SaveLayout(layout, dir / "p2.json");
    EXPECT_EQ(LoadLayout(dir / "p2.json").sampling_planes, on);
    EXPECT_EQ(LayoutToJson(layout, dir).contains("sampling_planes"), on);
  }
  // A bad value: one line naming the file and the field.
  for (const char* bad : {"1", R"("true")", "null", "[true]"}) {
    std::string text = plain;
    text.replace(text.find(R"("mesh")"), 0, std::string(R"("sampling_planes": )") + bad + ", ");
    WriteText(dir / "bad_layout.json", text);
    try {
      LoadLayout(dir / "bad_layout.json");
      ADD_FAILURE() << "no error for " << bad;
    } catch (const InputError& error) {
      const std::string message = error.what();
      EXPECT_NE(message.find("bad_layout.json: sampling_planes: expected true or false"),
                std::string::npos)
          << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
  fs::remove_all(dir);
}

// radiance.proxy: each choice by name, read back as written; a bad value is one
// line that lists the valid names.
TEST(Layout, ProxyParsesAndRoundTrips) {
  const fs::path dir = TempDir("proxy");
  const std::string plain = LayoutText(R"({"source": {"view": "0000"}})");
  for (ProxyChoice proxy : {ProxyChoice::kAuto, ProxyChoice::kDepthMaps, ProxyChoice::kPlane}) {
    std::string text = plain;
    text.replace(text.find(R"("mesh")"), 0,
                 R"("radiance": {"proxy": ")" + std::string(ToString(proxy)) + R"("}, )");
    WriteText(dir / "p.json", text);
    const Layout layout = LoadLayout(dir / "p.json");
    EXPECT_EQ(layout.radiance.proxy, proxy) << ToString(proxy);
    SaveLayout(layout, dir / "p2.json");
    EXPECT_EQ(LoadLayout(dir / "p2.json").radiance.proxy, proxy) << ToString(proxy);
  }
  for (const char* bad : {R"("depth")", "2", R"("")"}) {
    ExpectBadRadianceField(dir, plain, "proxy", bad);
  }
  std::string text = plain;
  text.replace(text.find(R"("mesh")"), 0, R"("radiance": {"proxy": "mesh"}, )");
  WriteText(dir / "bad.json", text);
  try {
    LoadLayout(dir / "bad.json");
    ADD_FAILURE() << "no error";
  } catch (const InputError& error) {
    EXPECT_NE(
        std::string(error.what())
            .find(R"(radiance.proxy: unknown proxy "mesh" (expected auto, depth_maps or plane))"),
        std::string::npos)
        << error.what();
  }
}

// radiance.minification: "mip" (the default, not written back) or "none"; a bad
// value is one line naming the file and the field.
TEST(Layout, MinificationParsesAndRoundTrips) {
  const fs::path dir = TempDir("minification");
  const std::string plain = LayoutText(R"({"source": {"view": "0000"}})");
  WriteText(dir / "plain.json", plain);
  const Layout a = LoadLayout(dir / "plain.json");
  EXPECT_EQ(a.radiance.minification, scene::Minification::kMip);
  EXPECT_FALSE(LayoutToJson(a, dir).at("radiance").contains("minification"));
  for (const auto& [name, minification] : {std::pair{"mip", scene::Minification::kMip},
                                           std::pair{"none", scene::Minification::kNone}}) {
    std::string text = plain;
    text.replace(text.find(R"("mesh")"), 0,
                 std::string(R"("radiance": {"minification": ")") + name + R"("}, )");
    WriteText(dir / "m.json", text);
    const Layout b = LoadLayout(dir / "m.json");
    EXPECT_EQ(b.radiance.minification, minification) << name;
    SaveLayout(b, dir / "m2.json");
    EXPECT_EQ(LoadLayout(dir / "m2.json").radiance.minification, minification) << name;
    EXPECT_EQ(LayoutToJson(b, dir).at("radiance").contains("minification"),
              minification != scene::Minification::kMip)
        << name;
  }
  for (const char* bad : {R"("trilinear")", "true", R"("")"}) {
    ExpectBadRadianceField(dir, plain, "minification", bad);
  }
  ExpectBad(R"({"version": 1, "output": {"width": 64, "height": 48},
              "radiance": {"builtin": "teapot", "minification": "none"}, "fragments": []})",
            {"radiance.minification", "a 3D model is ray traced"});
}

// radiance.consensus_views: 6 (the default, not written back) or 0 to 16; a bad
// value is one line naming the file and the field.
TEST(Layout, ConsensusViewsParsesAndRoundTrips) {
  const fs::path dir = TempDir("consensus_views");
  const std::string plain = LayoutText(R"({"source": {"view": "0000"}})");
  WriteText(dir / "plain.json", plain);
  const Layout a = LoadLayout(dir / "plain.json");
  EXPECT_EQ(a.radiance.consensus_views, 6);
  EXPECT_FALSE(LayoutToJson(a, dir).at("radiance").contains("consensus_views"));
  for (int views : {0, 3, 16}) {
    std::string text = plain;
    text.replace(text.find(R"("mesh")"), 0,
                 R"("radiance": {"consensus_views": )" + std::to_string(views) + "}, ");
    WriteText(dir / "c.json", text);
    const Layout b = LoadLayout(dir / "c.json");
    EXPECT_EQ(b.radiance.consensus_views, views);
    SaveLayout(b, dir / "c2.json");
    EXPECT_EQ(LoadLayout(dir / "c2.json").radiance.consensus_views, views);
  }
  for (const char* bad : {"-1", "17", "2.5", R"("auto")", "true"}) {
    ExpectBadRadianceField(dir, plain, "consensus_views", bad);
  }
  ExpectBad(R"({"version": 1, "output": {"width": 64, "height": 48},
              "radiance": {"builtin": "teapot", "consensus_views": 4}, "fragments": []})",
            {"radiance.consensus_views", "a 3D model is ray traced"});
}

TEST(Layout, BadLayoutsNameTheField) {
  const std::string view = R"({"source": {"view": "0000"}})";
  ExpectBad(R"({"sequence": "s.json", "output": {"width": 1, "height": 1}, "fragments": []})",
            {"version", "missing"});
  ExpectBad(R"({"version": 7, "sequence": "s.json"})", {"version", "unsupported"});
  ExpectBad(LayoutText(view, R"({"width": 0, "height": 48})"), {"output", "at least 1"});
  ExpectBad(LayoutText(view, R"({"width": 64, "height": -3})"), {"output"});
  ExpectBad(LayoutText(R"({"source": {"view": "0000"}, "crop": [[0, 0], [5, 5]]})"),
            {"fragments[0].crop", "at least 3 points"});
  ExpectBad(
      LayoutText(R"({"source": {"view": "0000"}, "crop": [[0, 0], [10, 10], [10, 0], [0, 10]]})"),
      {"fragments[0].crop", "crosses itself"});
  ExpectBad(LayoutText(R"({"source": {"view": "0000"}, "crop": [[0, 0], [5, 0], [10, 0]]})"),
            {"fragments[0].crop"});
  // JSON has no NaN literal: overflowing numbers (inf) and non-numbers stand in.
  ExpectBad(LayoutText(R"({"source": {"view": "0000"}, "placement": {"translate": [1e999, 0]}})"),
            {"1e999"});  // overflow is a parse error: named by its text
  ExpectBad(LayoutText(R"({"source": {"view": "0000"}, "placement": {"translate": ["NaN", 0]}})"),
            {"fragments[0].placement.translate[0]", "finite"});
  ExpectBad(LayoutText(R"({"source": {"view": "0000"}, "placement": {"rotate_deg": "nan"}})"),
            {"fragments[0].placement.rotate_deg", "finite"});
  ExpectBad(
      LayoutText(
          R"({"source": {"view": "0000"}, "placement": {"matrix": [[1, 0, 0], [null, 1, 0]]}})"),
      {"fragments[0].placement.matrix[1][0]"});
  ExpectBad(LayoutText(R"({"source": {"view": "0000"}, "placement": {"scale": 0}})"),
            {"fragments[0].placement", "singular"});
  ExpectBad(LayoutText(R"({"source": {"spherical": {}}})"), {"fragments[0].source", "spherical"});
  ExpectBad(LayoutText(R"({"source": {"view": "0000"}, "placment": {}})"),
            {"fragments[0].placment", "unknown field"});
  ExpectBad(LayoutText(
                R"({"source": {"xslit": {"from_view": "0", "to_view": "1", "size": [10, 10],
                                 "second_slit_distance": 0}}})"),
            {"fragments[0].source.xslit.second_slit_distance"});
  ExpectBad(LayoutText(R"({"source": {"glc": {"size": [10, 10], "generators": [
      {"pixel": [0, 0], "origin": [0, 0, 0], "direction": [0, 0, 1]},
      {"pixel": [5, 5], "origin": [1, 0, 0], "direction": [0, 0, 1]},
      {"pixel": [9, 9], "origin": [0, 1, 0], "direction": [0, 0, 1]}]}}})"),
            {"fragments[0].source.glc.generators", "collinear"});
  ExpectBad(
      R"({"version": 1, "sequence": "s.json", "output": {"width": 4, "height": 4},
          "fragments": []})",
      {"fragments", "no fragments"});
  ExpectBad(LayoutText(view) + "x", {});  // JSON syntax error names the file
}

// A layout that ray traces a 3D model: no sequence, glc or camera fragments.
std::string ModelLayoutText(const std::string& radiance, const std::string& fragment,
                            const std::string& extra = "") {
  return R"({"version": 1, "output": {"width": 64, "height": 48}, "radiance": )" + radiance +
         extra + R"(, "fragments": [)" + fragment + "]}";
}

const char* const kCameraFragment = R"({"source": {"camera": {"width": 64, "height": 48,
    "intrinsics": {"fx": 50, "fy": 50, "cx": 31.5, "cy": 23.5},
    "look_at": {"center": [3, 0, 1], "target": [0, 0, 0]}}}})";

TEST(Layout, ModelLayoutsParseAndRoundTrip) {
  const fs::path dir = TempDir("model");
  WriteText(dir / "scene.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  WriteText(dir / "obj.json", ModelLayoutText(R"({"model": "scene.obj"})", kCameraFragment));
  const Layout obj = LoadLayout(dir / "obj.json");
  ASSERT_TRUE(obj.radiance.model.has_value());
  EXPECT_EQ(obj.radiance.model->obj, (dir / "scene.obj").lexically_normal());
  EXPECT_TRUE(obj.sequence.empty());
  ASSERT_EQ(obj.fragments[0].kind, FragmentKind::kCamera);
  const calib::Camera& camera = obj.fragments[0].camera;
  EXPECT_EQ(camera.width, 64);
  // look_at: the optical axis points from the centre at the target.
  EXPECT_LT((calib::CameraCenter(camera) - Eigen::Vector3d(3, 0, 1)).norm(), 1e-12);
  EXPECT_LT((calib::OpticalAxis(camera) - Eigen::Vector3d(-3, 0, -1).normalized()).norm(), 1e-12);
  // Written and read back: the same model, camera and no sequence.
  SaveLayout(obj, dir / "saved.json");
  const nlohmann::json saved = io::ReadJsonFile(dir / "saved.json");
  EXPECT_FALSE(saved.contains("sequence"));
  EXPECT_EQ(saved["radiance"]["model"], "scene.obj");
  const Layout back = LoadLayout(dir / "saved.json");
  EXPECT_EQ(back.radiance.model->obj, obj.radiance.model->obj);
  EXPECT_LT(
      (back.fragments[0].camera.world_from_cam.matrix() - camera.world_from_cam.matrix()).norm(),
      1e-12);
  WriteText(dir / "builtin.json",
            ModelLayoutText(R"({"builtin": "teapot", "seed": 3})", kCameraFragment));
  const Layout builtin = LoadLayout(dir / "builtin.json");
  EXPECT_EQ(builtin.radiance.model->builtin, "teapot");
  EXPECT_EQ(builtin.radiance.model->seed, 3u);
  fs::remove_all(dir);
}

TEST(Layout, BadModelLayoutsNameTheField) {
  const std::string camera = kCameraFragment;
  ExpectBad(ModelLayoutText(R"({"model": "missing.obj"})", camera),
            {"radiance.model", "no such file", "missing.obj"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapotx"})", camera),
            {"radiance.builtin", "unknown built-in scene \"teapotx\"",
             "(expected city, teapot, figure, turntable)"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot"})", camera, R"(, "sequence": "s.json")"),
            {"sequence", "not both"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot", "model": "a.obj"})", camera),
            {"radiance", "not both"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot", "proxy": "plane"})", camera),
            {"radiance.proxy"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot", "plane_z": 0})", camera),
            {"radiance.plane_z", "a 3D model is ray traced"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot"})", camera, R"(, "sampling_planes": true)"),
            {"sampling_planes", "fitted to a sequence's depth", "radiance.builtin"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot", "seed": -1})", camera),
            {"radiance.seed", "unsigned integer"});
  ExpectBad(ModelLayoutText(R"({"model": "scene.obj", "seed": 2})", camera), {"radiance.seed"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot"})", R"({"source": {"pushbroom": {
      "from_view": "0000", "to_view": "0001", "size": [8, 8]}}})"),
            {"fragments[0].source.pushbroom", "needs a sequence"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot"})", R"({"source": {"camera": {"width": 0,
      "height": 48, "intrinsics": {"fx": 50, "fy": 50, "cx": 31.5, "cy": 23.5},
      "look_at": {"center": [3, 0, 1], "target": [0, 0, 0]}}}})"),
            {"fragments[0].source.camera.width"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot"})", R"({"source": {"camera": {"width": 64,
      "height": 48, "intrinsics": {"fx": 50, "fy": 50, "cx": 31.5, "cy": 23.5},
      "look_at": {"center": [3, 0, 1], "target": [0, 0, 0]}, "world_from_cam": []}}})"),
            {"fragments[0].source.camera.look_at", "not both"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot"})", R"({"source": {"view": "0000"}})"),
            {"fragments[0].source.view", "needs a sequence"});
  ExpectBad(R"({"version": 1, "output": {"width": 4, "height": 4}, "fragments": []})",
            {"sequence", "missing"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot"})", R"({"source": {"camera": {"width": 64,
      "height": 48, "intrinsics": {"fx": -5, "fy": 50, "cx": 31.5, "cy": 23.5},
      "look_at": {"center": [3, 0, 1], "target": [0, 0, 0]}}}})"),
            {"fragments[0].source.camera.intrinsics"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot"})", R"({"source": {"camera": {"width": 64,
      "height": 48, "intrinsics": {"fx": 50, "fy": 50, "cx": 31.5, "cy": 23.5}}}})"),
            {"fragments[0].source.camera", "world_from_cam"});
  ExpectBad(ModelLayoutText(R"({"builtin": "teapot"})", R"({"source": {"camera": {"width": 64,
      "height": 48, "intrinsics": {"fx": 50, "fy": 50, "cx": 31.5, "cy": 23.5},
      "look_at": {"center": [0, 0, 1], "target": [0, 0, 0]}}}})"),
            {"fragments[0].source.camera.look_at"});  // looking along up
}

TEST(Layout, BadReferencesToTheSequenceNameTheField) {
  const calib::Sequence sequence =
      testing::MakeSequence({testing::NadirCamera({0, 0, 10}, 32, 24, 30)});
  Layout layout;
  layout.where = "my_layout.json";
  layout.width = 64;
  layout.height = 48;
  FragmentSpec f;
  f.view = "nope";
  layout.fragments.push_back(f);
  try {
    BuildMesh(layout, sequence);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "my_layout.json: fragments[0].source.view: unknown view \"nope\""),
              std::string::npos)
        << e.what();
  }
  layout.fragments[0].view = "0000";
  layout.fragments[0].output_from_fragment = MakePlacement({200, 10});
  try {
    BuildMesh(layout, sequence);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("my_layout.json: fragments[0].placement"),
              std::string::npos);
    EXPECT_NE(std::string(e.what()).find("entirely outside"), std::string::npos) << e.what();
  }
  layout.fragments[0].output_from_fragment = MakePlacement({10, 10});
  layout.fragments[0].crop = {{0, 0}, {40, 0}, {0, 10}};  // beyond the 32 px wide view
  EXPECT_THROW(BuildMesh(layout, sequence), InputError);
  layout.fragments[0].crop.clear();
  layout.fragments[0].output_from_fragment.matrix()(1, 1) = std::nan("");
  EXPECT_THROW(BuildMesh(layout, sequence), InputError);
  // A view looking 150 degrees away from a nadir one cannot share its frame: the
  // mean direction is 75 degrees from both, their fields of view reach past 85.
  calib::Camera side = testing::NadirCamera({0, 0, 10}, 32, 24, 30);
  side.world_from_cam.linear() =
      Eigen::AngleAxisd(2.6, Eigen::Vector3d::UnitX()).matrix() * side.world_from_cam.linear();
  const calib::Sequence two =
      testing::MakeSequence({testing::NadirCamera({0, 0, 10}, 32, 24, 30), side});
  layout.fragments[0].output_from_fragment = Eigen::Affine2d::Identity();
  FragmentSpec g;
  g.view = "0001";
  layout.fragments.push_back(g);
  try {
    BuildMesh(layout, two);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("my_layout.json: fragments["), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("degrees with the mosaic frame's normal"),
              std::string::npos);
  }
}

// --- Through the CLI: exit code 2, one line, nothing written ---------------------

int RunCommand(const std::string& command, std::string* stderr_text) {
  const fs::path log = fs::temp_directory_path() /
                       ("rayspace_layout_test_stderr_" + std::to_string(::getpid()) + ".txt");
  const int status = std::system((command + " 2> " + log.string()).c_str());
  std::ifstream in(log);
  stderr_text->assign(std::istreambuf_iterator<char>(in), {});
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(RenderCommand, BadLayoutsExitWithCode2AndWriteNothing) {
  const fs::path dir = TempDir("cli");
  // A tiny real sequence: two nadir views with images on disk.
  const testing::GroundPlane ground;
  calib::Sequence sequence = testing::MakeSequence(
      {testing::NadirCamera({0, 0, 20}, 48, 32, 40), testing::NadirCamera({6, 0, 20}, 48, 32, 40)});
  const testing::ImageViews images(ground, sequence);
  fs::create_directories(dir / "seq/images");
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    sequence.views[i].image = dir / "seq/images" / (sequence.views[i].id + ".png");
    io::WriteImage(sequence.views[i].image, images.image(i), io::PixelType::kUint8);
  }
  calib::SaveSequence(sequence, dir / "seq/views.json");

  const std::string binary = RAYSPACE_BINARY;
  const fs::path out = dir / "out";
  fs::create_directories(out);
  std::string err;
  // (Each run starts the executable, so only a few cases here; the rest are
  // covered in-process above.) A good layout first: it renders.
  WriteText(dir / "good.json", LayoutText(R"({"source": {"view": "0000"}},
      {"source": {"view": "0001"}, "placement": {"translate": [10, 2]}})"));
  ASSERT_EQ(
      RunCommand(binary + " render " + (dir / "good.json").string() + " -o " +
                     (out / "good.png").string() + " --export-rays " + (out / "rays.exr").string() +
                     " --layout-map " + (out / "map.png").string() + " -q",
                 &err),
      0)
      << err;
  EXPECT_TRUE(fs::exists(out / "good.png"));
  EXPECT_TRUE(fs::exists(out / "rays.exr"));
  EXPECT_TRUE(fs::exists(out / "map.png"));
  fs::remove_all(out);
  fs::create_directories(out);

  const std::vector<std::pair<std::string, std::string>> cases = {
      {LayoutText(R"({"source": {"view": "9999"}})"), "fragments[0].source.view"},
      {LayoutText(R"({"source": {"view": "0000"}, "crop": [[0, 0], [1, 1]]})"),
       "fragments[0].crop"},
      {LayoutText(R"({"source": {"view": "0000"}, "placement": {"translate": ["NaN", 0]}})"),
       "fragments[0].placement.translate[0]"},
      {LayoutText(R"({"source": {"view": "0000"}, "placement": {"translate": [-500, 0]}})"),
       "fragments[0].placement"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const fs::path layout = dir / ("bad" + std::to_string(i) + ".json");
    WriteText(layout, cases[i].first);
    const int code =
        RunCommand(binary + " render " + layout.string() + " -o " + (out / "p.png").string() +
                       " --export-rays " + (out / "r.exr").string() + " --layout-map " +
                       (out / "m.png").string() + " -q",
                   &err);
    EXPECT_EQ(code, 2) << cases[i].first << "\n" << err;
    EXPECT_NE(err.find(layout.filename().string()), std::string::npos) << err;
    EXPECT_NE(err.find(cases[i].second), std::string::npos) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_TRUE(fs::is_empty(out)) << "case " << i << " wrote something";
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::mosaic

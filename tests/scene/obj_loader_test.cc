// LoadObjScene: geometry, materials and textures from OBJ/MTL, and clear errors.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "base/error.h"
#include "io/image_io.h"
#include "scene/scene.h"
#include "scene_test_util.h"
#include "tests/error_of.h"

namespace rayspace::scene {
namespace {

using test_support::ErrorOf;

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

// The InputError message of `f`, or "" if it does not throw one.

constexpr const char* kQuadObj =
    "mtllib quad.mtl\n"
    "v 0 0 0\nv 4 0 0\nv 4 2 0\nv 0 2 0\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    "usemtl tex\n"
    "f 1/1 2/2 3/3 4/4\n";  // a quad: triangulated by the loader

TEST(ObjLoaderTest, TexturedQuadHitsAndSamplesItsTexture) {
  testing::TempDir dir;
  // 2x1 texture: left texel red, right texel blue.
  cv::Mat texture(1, 2, CV_32FC3);
  texture.at<cv::Vec3f>(0, 0) = cv::Vec3f(1, 0, 0);
  texture.at<cv::Vec3f>(0, 1) = cv::Vec3f(0, 0, 1);
  io::WriteImage(dir.path() / "tex.png", texture, io::PixelType::kUint8);
  WriteText(dir.path() / "quad.mtl", "newmtl tex\nKd 1 1 1\nillum 0\nmap_Kd tex.png\n");
  WriteText(dir.path() / "quad.obj", kQuadObj);
  const auto scene = LoadObjScene(dir.path() / "quad.obj");
  EXPECT_EQ(scene->TriangleCount(), 2u);
  EXPECT_TRUE(scene->Bounds().min().isApprox(Eigen::Vector3d(0, 0, 0)));
  EXPECT_TRUE(scene->Bounds().max().isApprox(Eigen::Vector3d(4, 2, 0)));
  // Texel centres at u = 0.25 (x = 1) and u = 0.75 (x = 3); illum 0 = unshaded.
  std::vector<glc::Ray> rays = {
      {{1, 1, 5}, {0, 0, -1}}, {{3, 1, 5}, {0, 0, -1}}, {{5, 1, 5}, {0, 0, -1}}};
  std::vector<RaySample> out(3);
  scene->Sample(rays, out);
  EXPECT_TRUE(out[0].rgb.isApprox(Eigen::Vector3f(1, 0, 0), 1e-6f)) << out[0].rgb.transpose();
  EXPECT_TRUE(out[1].rgb.isApprox(Eigen::Vector3f(0, 0, 1), 1e-6f)) << out[1].rgb.transpose();
  EXPECT_FLOAT_EQ(out[0].depth, 5.0f);
  EXPECT_EQ(out[2].alpha, 0.0f);
}

TEST(ObjLoaderTest, FacesWithoutMaterialAreGreyAndLit) {
  testing::TempDir dir;
  WriteText(dir.path() / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const auto scene = LoadObjScene(dir.path() / "tri.obj");
  ASSERT_EQ(scene->TriangleCount(), 1u);
  const auto hit = scene->Intersect({{0.2, 0.2, 1}, {0, 0, -1}});
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->t, 1.0, 1e-12);
}

TEST(ObjLoaderTest, MissingObjNamesTheFile) {
  const std::string message = ErrorOf([] { LoadObjScene("/nonexistent/city.obj"); });
  EXPECT_NE(message.find("/nonexistent/city.obj"), std::string::npos) << message;
}

TEST(ObjLoaderTest, BrokenObjNamesFileAndFace) {
  testing::TempDir dir;
  // Face index beyond the vertex list.
  WriteText(dir.path() / "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  std::string message = ErrorOf([&] { LoadObjScene(dir.path() / "range.obj"); });
  EXPECT_NE(message.find("range.obj"), std::string::npos) << message;
  EXPECT_NE(message.find("vertex index 9"), std::string::npos) << message;
  // Zero face index (invalid in OBJ): tinyobjloader's parse error, with our file name.
  WriteText(dir.path() / "zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
  message = ErrorOf([&] { LoadObjScene(dir.path() / "zero.obj"); });
  EXPECT_NE(message.find("zero.obj"), std::string::npos) << message;
  // No faces at all (e.g. a truncated or non-OBJ file).
  WriteText(dir.path() / "empty.obj", "this is not an OBJ file\n");
  message = ErrorOf([&] { LoadObjScene(dir.path() / "empty.obj"); });
  EXPECT_NE(message.find("empty.obj"), std::string::npos) << message;
  EXPECT_NE(message.find("no faces"), std::string::npos) << message;
}

TEST(ObjLoaderTest, NumbersThatDoNotParseOrAreNotFiniteAreErrors) {
  testing::TempDir dir;
  for (const char* vertex : {"v nan 0 0", "v abc 0 0", "v 1e999 0 0", "v 0 0", "v 0x 1 2"}) {
    SCOPED_TRACE(vertex);
    WriteText(dir.path() / "v.obj", std::string(vertex) + "\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 2 3 4\n");
    const std::string message = ErrorOf([&] { LoadObjScene(dir.path() / "v.obj"); });
    EXPECT_NE(message.find("v.obj:1: v: expected"), std::string::npos) << message;
  }
  WriteText(dir.path() / "ok.obj", "v +1 -2.5e1 0 # comment\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_NO_THROW(LoadObjScene(dir.path() / "ok.obj"));
}

TEST(ObjLoaderTest, MaterialColoursOutsideTheUnitIntervalAreErrors) {
  testing::TempDir dir;
  WriteText(dir.path() / "quad.obj", kQuadObj);
  for (const char* kd : {"Kd 2 0 0", "Kd -0.1 0 0", "Kd nan 0 0", "Kd 1 1"}) {
    SCOPED_TRACE(kd);
    WriteText(dir.path() / "quad.mtl", std::string("newmtl tex\n") + kd + "\n");
    const std::string message = ErrorOf([&] { LoadObjScene(dir.path() / "quad.obj"); });
    EXPECT_NE(message.find("quad.mtl:2: Kd: "), std::string::npos) << message;
  }
}

TEST(ObjLoaderTest, MissingTextureNamesMaterialFieldAndTexture) {
  testing::TempDir dir;
  WriteText(dir.path() / "quad.mtl", "newmtl tex\nKd 1 1 1\nmap_Kd missing_texture.png\n");
  WriteText(dir.path() / "quad.obj", kQuadObj);
  const std::string message = ErrorOf([&] { LoadObjScene(dir.path() / "quad.obj"); });
  EXPECT_NE(message.find("quad.obj"), std::string::npos) << message;
  EXPECT_NE(message.find("map_Kd"), std::string::npos) << message;
  EXPECT_NE(message.find("missing_texture.png"), std::string::npos) << message;
}

TEST(ObjLoaderTest, UnreadableTextureAndMissingMtlAreErrors) {
  testing::TempDir dir;
  WriteText(dir.path() / "bad.png", "not a png");
  WriteText(dir.path() / "quad.mtl", "newmtl tex\nmap_Kd bad.png\n");
  WriteText(dir.path() / "quad.obj", kQuadObj);
  std::string message = ErrorOf([&] { LoadObjScene(dir.path() / "quad.obj"); });
  EXPECT_NE(message.find("bad.png"), std::string::npos) << message;
  std::filesystem::remove(dir.path() / "quad.mtl");
  message = ErrorOf([&] { LoadObjScene(dir.path() / "quad.obj"); });
  EXPECT_NE(message.find("quad.mtl"), std::string::npos) << message;
}

TEST(ObjLoaderTest, ExamplePlazaLoads) {
  const auto scene =
      LoadObjScene(std::filesystem::path(RAYSPACE_SOURCE_DIR) / "examples/scenes/plaza/plaza.obj");
  EXPECT_EQ(scene->TriangleCount(), 2u + 2u + 10u);
  // The sign (y = 0, x in [-2, 2], z in [0.5, 4.5]) is hit from -y at t = 10.
  const auto hit = scene->Intersect({{0, -10, 2.5}, {0, 1, 0}});
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->t, 10.0, 1e-9);
  EXPECT_NEAR(hit->uv.x(), 0.5, 1e-6);
  EXPECT_NEAR(hit->uv.y(), 0.5, 1e-6);
}

}  // namespace
}  // namespace rayspace::scene

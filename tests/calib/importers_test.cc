// NeRF transforms.json and OpenCV FileStorage importers.
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "base/error.h"
#include "calib/nerf.h"
#include "calib/opencv_yaml.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "tests/calib/test_util.h"
#include "tests/error_of.h"

namespace rayspace::calib {
namespace {

using test_support::ErrorOf;

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kNerf = fs::path(RAYSPACE_SOURCE_DIR) / "tests/data/calib/nerf/transforms.json";
const fs::path kOpenCvData = "/usr/share/doc/opencv-doc/examples/data";

TEST(Nerf, KnownPosesAndIntrinsics) {
  const Sequence sequence = ImportNerf(kNerf, {.check_files = false});
  ASSERT_EQ(sequence.views.size(), 3u);
  const fs::path dir = fs::absolute(kNerf).parent_path();
  // Extension-less Blender paths get ".png".
  EXPECT_EQ(sequence.views[0].image, (dir / "train/r_0.png").lexically_normal());
  EXPECT_EQ(sequence.views[2].image, (dir / "train/side.jpg").lexically_normal());
  EXPECT_EQ(sequence.views[0].id, "r_0");  // ImportedViewIds: the file name, no extension

  // camera_angle_x over w = 800: fx = 400 / tan(angle/2) (1111.11 for the lego scene).
  const Camera& c0 = sequence.views[0].camera;
  EXPECT_EQ(c0.width, 800);
  EXPECT_EQ(c0.height, 600);
  EXPECT_NEAR(c0.intrinsics.fx, 400 / std::tan(0.6911112070083618 / 2), 1e-9);
  EXPECT_NEAR(c0.intrinsics.fx, 1111.111, 1e-3);
  EXPECT_DOUBLE_EQ(c0.intrinsics.fy, c0.intrinsics.fx);
  // Default principal point w/2, h/2 in the +0.5 convention = (399.5, 299.5).
  EXPECT_DOUBLE_EQ(c0.intrinsics.cx, 399.5);
  EXPECT_DOUBLE_EQ(c0.intrinsics.cy, 299.5);
  EXPECT_TRUE(c0.intrinsics.distortion.empty());
  // OpenGL identity: looks along world -z with image up = world +y.
  EXPECT_LT((OpticalAxis(c0) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-15);
  EXPECT_LT((c0.world_from_cam.linear().col(1) - Eigen::Vector3d(0, -1, 0)).norm(), 1e-15);

  // View 1 at (0,0,4) looking down: the world origin is at the principal point and
  // (1,0,0) is 1/4 focal length to the right.
  const Camera& c1 = sequence.views[1].camera;
  const auto origin = WorldToPixel(c1, Eigen::Vector3d::Zero());
  ASSERT_TRUE(origin);
  EXPECT_NEAR(origin->x(), 399.5, 1e-9);
  EXPECT_NEAR(origin->y(), 299.5, 1e-9);
  const auto right = WorldToPixel(c1, Eigen::Vector3d(1, 0, 0));
  ASSERT_TRUE(right);
  EXPECT_NEAR(right->x(), 399.5 + c1.intrinsics.fx / 4, 1e-9);
  const auto up = WorldToPixel(c1, Eigen::Vector3d(0, 1, 0));
  ASSERT_TRUE(up);
  EXPECT_LT(up->y(), 299.5);  // world +y is image up

  // View 2: per-frame fl_x, cx, cy and distortion; on +x looking at the origin, up = +z.
  const Camera& c2 = sequence.views[2].camera;
  EXPECT_DOUBLE_EQ(c2.intrinsics.fx, 500);
  EXPECT_DOUBLE_EQ(c2.intrinsics.fy, 500);
  EXPECT_DOUBLE_EQ(c2.intrinsics.cx, 409.5);
  EXPECT_DOUBLE_EQ(c2.intrinsics.cy, 289.5);
  EXPECT_EQ(c2.intrinsics.distortion, (std::vector<double>{-0.05, 0, 0, 0.001}));
  EXPECT_LT((CameraCenter(c2) - Eigen::Vector3d(5, 0, 0)).norm(), 1e-15);
  EXPECT_LT((OpticalAxis(c2) - Eigen::Vector3d(-1, 0, 0)).norm(), 1e-15);
  EXPECT_LT((c2.world_from_cam.linear().col(1) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-15);
}

TEST(Nerf, ImagesAndErrors) {
  testing::TempDir dir;
  json root = io::ReadJsonFile(kNerf);
  io::WriteJsonFileAtomic(dir / "transforms.json", root);
  EXPECT_CONTAINS(ErrorOf([&] { ImportNerf(dir / "transforms.json"); }),
                  "transforms.json: frames[0].image: file not found");
  // Size from the image header when w/h are absent.
  root.erase("w");
  root.erase("h");
  root["frames"] = json::array({root["frames"][0]});
  io::WriteImage(dir / "train/r_0.png", cv::Mat(30, 40, CV_8UC3, cv::Scalar::all(0)),
                 io::PixelType::kUint8);
  io::WriteJsonFileAtomic(dir / "transforms.json", root);
  const Sequence sequence = ImportNerf(dir / "transforms.json");
  EXPECT_EQ(sequence.views[0].camera.width, 40);
  EXPECT_DOUBLE_EQ(sequence.views[0].camera.intrinsics.cx, 19.5);

  json bad = root;
  bad.erase("camera_angle_x");
  io::WriteJsonFileAtomic(dir / "transforms.json", bad);
  EXPECT_CONTAINS(ErrorOf([&] { ImportNerf(dir / "transforms.json"); }),
                  "frames[0]: no focal length");
  bad = root;
  bad["frames"][0]["transform_matrix"][0][0] = 2;
  io::WriteJsonFileAtomic(dir / "transforms.json", bad);
  EXPECT_CONTAINS(ErrorOf([&] { ImportNerf(dir / "transforms.json"); }),
                  "frames[0].transform_matrix: rotation is not orthonormal");
  bad = root;
  bad["camera_angle_x"] = 4;
  io::WriteJsonFileAtomic(dir / "transforms.json", bad);
  EXPECT_CONTAINS(ErrorOf([&] { ImportNerf(dir / "transforms.json"); }),
                  "camera_angle_x: expected 0 < angle < pi");
  bad = root;
  bad["frames"][0].erase("file_path");
  io::WriteJsonFileAtomic(dir / "transforms.json", bad);
  EXPECT_CONTAINS(ErrorOf([&] { ImportNerf(dir / "transforms.json"); }),
                  "frames[0].file_path: missing");
}

TEST(OpenCvYaml, ReadsOpenCvSampleFile) {
  const fs::path file = kOpenCvData / "left_intrinsics.yml";
  if (!fs::exists(file)) GTEST_SKIP() << file << " missing: install the opencv-doc package";
  const OpenCvIntrinsics in = ReadOpenCvIntrinsics(file);
  EXPECT_NEAR(in.intrinsics.fx, 5.3591573396163199e+02, 1e-12);
  EXPECT_NEAR(in.intrinsics.fy, 5.3591573396163199e+02, 1e-12);
  EXPECT_NEAR(in.intrinsics.cx, 3.4228315473308373e+02, 1e-12);
  EXPECT_NEAR(in.intrinsics.cy, 2.3557082909788173e+02, 1e-12);
  ASSERT_EQ(in.intrinsics.distortion.size(), 5u);
  EXPECT_NEAR(in.intrinsics.distortion[4], 2.3839153080878486e-01, 1e-15);
  EXPECT_EQ(in.width, 640);
  EXPECT_EQ(in.height, 480);
}

TEST(OpenCvYaml, WriteReadRoundTrip) {
  testing::TempDir dir;
  Camera camera;
  camera.width = 1280;
  camera.height = 720;
  camera.intrinsics = {1000.25, 999.5, 640.125,
                       360.75,  0.5,   {-0.1, 0.01, 1e-4, -2e-4, 0.003, 0.1, 0.02, 0.003}};
  for (const char* name : {"cam.yml", "cam.yaml", "cam.xml"}) {
    SCOPED_TRACE(name);
    WriteOpenCvIntrinsics(dir / name, camera, {{"avg_reprojection_error", 0.25}, {"nframes", 3}});
    const OpenCvIntrinsics back = ReadOpenCvIntrinsics(dir / name);
    EXPECT_EQ(back.intrinsics.fx, camera.intrinsics.fx);
    EXPECT_EQ(back.intrinsics.skew, camera.intrinsics.skew);
    EXPECT_EQ(back.intrinsics.cy, camera.intrinsics.cy);
    EXPECT_EQ(back.intrinsics.distortion, camera.intrinsics.distortion);
    EXPECT_EQ(back.width, 1280);
    cv::FileStorage storage((dir / name).string(), cv::FileStorage::READ);
    EXPECT_EQ(static_cast<double>(storage["avg_reprojection_error"]), 0.25);
  }
}

TEST(OpenCvYaml, BadIntrinsicsFiles) {
  testing::TempDir dir;
  testing::WriteText(dir / "a.yml", "%YAML:1.0\n---\nimage_width: 640\n");
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "a.yml"); }),
                  "a.yml: camera_matrix: missing");
  testing::WriteText(
      dir / "b.yml",
      "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 2\n   cols: 2\n   dt: d\n"
      "   data: [ 1., 0., 0., 1. ]\n");
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "b.yml"); }),
                  "b.yml: camera_matrix: expected 3x3");
  testing::WriteText(
      dir / "c.yml",
      "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 500., 0., 320., 0., 500., 240., 0., 0., 1. ]\n"
      "distortion_coefficients: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n"
      "   data: [ 0.1, 0.2, 0.3 ]\n");
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "c.yml"); }),
                  "c.yml: distortion_coefficients: expected 4, 5, 8, 12 or 14 numbers, got 3");
  testing::WriteText(dir / "d.yml", "this: [is not: valid");
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "d.yml"); }),
                  "d.yml:1: '[' is not closed");
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "absent.yml"); }),
                  "absent.yml: cannot open file");
  // A top level that is not a map.
  testing::WriteText(dir / "seq.yml", "%YAML:1.0\n- a\n- b\n");
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "seq.yml"); }),
                  "seq.yml: expected named matrices (camera_matrix, ...) at the top level, not a "
                  "sequence");
  testing::WriteText(dir / "seq.json", "[1, 2]");
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "seq.json"); }), "seq.json: ");
}

TEST(OpenCvYaml, DeeplyNestedFilesAreRejected) {
  testing::TempDir dir;
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  testing::WriteText(dir / "flow.yml", "%YAML:1.0\n---\na: " + deep + "\n");
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "flow.yml"); }),
                  "flow.yml:3: nested deeper than 100 levels");
  testing::WriteText(dir / "flow.json", "{\"a\": " + deep + "}");
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "flow.json"); }), "nested deeper");
  std::string block = "%YAML:1.0\n---\n";
  for (int i = 0; i < 200; ++i) block += std::string(i, ' ') + "k:\n";
  testing::WriteText(dir / "block.yml", block);
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "block.yml"); }), "nested deeper");
  std::string dashes = "%YAML:1.0\n---\na:\n";
  for (int i = 0; i < 200; ++i) dashes += "- ";
  testing::WriteText(dir / "dashes.yml", dashes + "1\n");
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "dashes.yml"); }), "nested deeper");
  std::string xml = "<?xml version=\"1.0\"?>\n<opencv_storage>";
  for (int i = 0; i < 200; ++i) xml += "<a>";
  testing::WriteText(dir / "deep.xml", xml);
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "deep.xml"); }), "nested deeper");
  testing::WriteText(dir / "cam.yml.gz", "x");
  EXPECT_CONTAINS(ErrorOf([&] { ReadOpenCvIntrinsics(dir / "cam.yml.gz"); }), "compressed");
}

TEST(OpenCvYaml, HugeRotationVectorsAreNotWrittenAsNanPoses) {
  testing::TempDir dir;
  Camera camera;
  camera.width = 640;
  camera.height = 480;
  camera.intrinsics = {530, 530, 320.5, 240.25, 0, {}};
  WriteOpenCvIntrinsics(dir / "cam.yml", camera);
  const json poses = {
      {"poses", {{{"image", "a.png"}, {"rvec", {1e308, 1e308, 1e308}}, {"tvec", {0, 0, 1}}}}}};
  testing::WriteText(dir / "poses.json", poses.dump());
  EXPECT_CONTAINS(
      ErrorOf([&] { ImportOpenCv(dir / "cam.yml", dir / "poses.json", {.check_files = false}); }),
      "poses[0].world_from_cam: must be finite");
}

TEST(OpenCvYaml, ImportWithPosesMatchesProjectPoints) {
  testing::TempDir dir;
  Camera camera;
  camera.width = 640;
  camera.height = 480;
  camera.intrinsics = {530, 530, 320.5, 240.25, 0, {-0.2, 0.05, 0.001, 0.0005, 0.01}};
  WriteOpenCvIntrinsics(dir / "cam.yml", camera);
  const cv::Vec3d rvec(0.1, -0.2, 0.3), tvec(0.5, -0.25, 4);
  const json poses = {
      {"poses",
       {{{"image", "img/0.png"},
         {"rvec", {rvec[0], rvec[1], rvec[2]}},
         {"tvec", {tvec[0], tvec[1], tvec[2]}}},
        {{"image", "img/1.png"},
         {"id", "nadir"},
         {"world_from_cam", {{1, 0, 0, 0}, {0, -1, 0, 0}, {0, 0, -1, 10}, {0, 0, 0, 1}}}}}}};
  io::WriteJsonFileAtomic(dir / "poses.json", poses);
  const Sequence sequence =
      ImportOpenCv(dir / "cam.yml", dir / "poses.json", {.check_files = false});
  ASSERT_EQ(sequence.views.size(), 2u);
  EXPECT_EQ(sequence.views[0].id, "0");
  EXPECT_EQ(sequence.views[1].id, "nadir");
  EXPECT_EQ(sequence.views[0].image, (dir.path() / "img/0.png").lexically_normal());
  EXPECT_LT((CameraCenter(sequence.views[1].camera) - Eigen::Vector3d(0, 0, 10)).norm(), 1e-15);
  // rvec/tvec are cam_from_world: same pixels as cv::projectPoints.
  const std::vector<cv::Point3d> points = {{0, 0, 0}, {0.3, -0.2, 0.1}, {-0.5, 0.4, 1}};
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, rvec, tvec, cv::Mat(CameraMatrix(camera.intrinsics)),
                    cv::Mat(camera.intrinsics.distortion, true), expected);
  for (size_t i = 0; i < points.size(); ++i) {
    const auto pixel = ProjectToPixel(sequence.views[0].camera,
                                      Eigen::Vector3d(points[i].x, points[i].y, points[i].z));
    ASSERT_TRUE(pixel);
    EXPECT_NEAR(pixel->x(), expected[i].x, 1e-9);
    EXPECT_NEAR(pixel->y(), expected[i].y, 1e-9);
  }
  // Images are checked unless told otherwise.
  EXPECT_CONTAINS(ErrorOf([&] { ImportOpenCv(dir / "cam.yml", dir / "poses.json"); }),
                  "poses.json: poses[0].image: file not found");
  // Both pose forms at once is an error.
  json both = poses;
  both["poses"][1]["rvec"] = {0, 0, 0};
  io::WriteJsonFileAtomic(dir / "poses.json", both);
  EXPECT_CONTAINS(
      ErrorOf([&] { ImportOpenCv(dir / "cam.yml", dir / "poses.json", {.check_files = false}); }),
      "poses[1]: give either \"world_from_cam\" or \"rvec\" and \"tvec\"");
  json partial = poses;
  partial["poses"][0].erase("tvec");
  io::WriteJsonFileAtomic(dir / "poses.json", partial);
  EXPECT_CONTAINS(
      ErrorOf([&] { ImportOpenCv(dir / "cam.yml", dir / "poses.json", {.check_files = false}); }),
      "poses[0]: \"rvec\" and \"tvec\" go together");
}

}  // namespace
}  // namespace rayspace::calib

#include "calib/colmap.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>

#include "base/error.h"
#include "io/image_io.h"
#include "tests/calib/test_util.h"

namespace rayspace::calib {
namespace {

namespace fs = std::filesystem;

const fs::path kTextModel = fs::path(RAYSPACE_SOURCE_DIR) / "tests/data/calib/colmap_text";

ColmapImportOptions NoFileCheck(const fs::path& image_dir = {}) {
  ColmapImportOptions options;
  options.image_dir = image_dir;
  options.check_files = false;
  return options;
}

std::string ImportError(const fs::path& dir, const ColmapImportOptions& options = NoFileCheck()) {
  try {
    ImportColmap(dir, options);
  } catch (const InputError& error) {
    return error.what();
  }
  return "(no error)";
}

// COLMAP's own projection, written independently of calib/: X_cam = R(q) X + t,
// pinhole u = fx X/Z + cx with COLMAP's principal point (pixel centres at +0.5).
Eigen::Vector2d ColmapPinholeProject(const Eigen::Quaterniond& q, const Eigen::Vector3d& t,
                                     double fx, double fy, double cx, double cy,
                                     const Eigen::Vector3d& x) {
  const Eigen::Vector3d p = q.normalized() * x + t;
  return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy};
}

TEST(Colmap, PixelConventionConvertedOnce) {
  // A COLMAP principal point at the exact image centre (W/2, H/2) is rayspace's
  // ((W-1)/2, (H-1)/2).
  EXPECT_EQ(FromCornerPixelConvention(Eigen::Vector2d(320, 240)), Eigen::Vector2d(319.5, 239.5));
  EXPECT_EQ(ToCornerPixelConvention(Eigen::Vector2d(319.5, 239.5)), Eigen::Vector2d(320, 240));
}

TEST(Colmap, TextModelWithKnownPoses) {
  const Sequence sequence = ImportColmap(kTextModel, NoFileCheck());
  ASSERT_EQ(sequence.views.size(), 5u);
  // Ordered by name.
  EXPECT_EQ(sequence.views[0].id, "a_identity");  // ImportedViewIds: no extension
  EXPECT_EQ(sequence.views[4].id, "e_opencv");
  // Images default to the model folder (no images/ next to it).
  EXPECT_EQ(sequence.views[0].image,
            (fs::absolute(kTextModel) / "a_identity.png").lexically_normal());

  // a: SIMPLE_PINHOLE f=500 c=(320,240), identity rotation, t = (0,0,5): centre (0,0,-5).
  const Camera& a = sequence.views[0].camera;
  EXPECT_EQ(a.width, 640);
  EXPECT_DOUBLE_EQ(a.intrinsics.fx, 500);
  EXPECT_DOUBLE_EQ(a.intrinsics.fy, 500);
  EXPECT_DOUBLE_EQ(a.intrinsics.cx, 319.5);
  EXPECT_DOUBLE_EQ(a.intrinsics.cy, 239.5);
  EXPECT_TRUE(a.intrinsics.distortion.empty());
  EXPECT_LT((CameraCenter(a) - Eigen::Vector3d(0, 0, -5)).norm(), 1e-15);
  // Same pixel as COLMAP's projection, minus the half pixel.
  const Eigen::Vector3d point(1, 0.5, 5);
  const Eigen::Vector2d colmap_pixel = ColmapPinholeProject(
      Eigen::Quaterniond(1, 0, 0, 0), Eigen::Vector3d(0, 0, 5), 500, 500, 320, 240, point);
  EXPECT_EQ(colmap_pixel, Eigen::Vector2d(370, 265));
  const auto pixel = ProjectToPixel(a, point);
  ASSERT_TRUE(pixel);
  EXPECT_LT((*pixel - (colmap_pixel - Eigen::Vector2d(0.5, 0.5))).norm(), 1e-12);

  // b: PINHOLE, 90 degrees about z, t = (1,2,3): centre = -R^T t = (-2, 1, -3).
  const Camera& b = sequence.views[1].camera;
  EXPECT_DOUBLE_EQ(b.intrinsics.fy, 510);
  EXPECT_DOUBLE_EQ(b.intrinsics.cx, 329.5);
  EXPECT_LT((CameraCenter(b) - Eigen::Vector3d(-2, 1, -3)).norm(), 1e-15);
  // Camera x axis (world) = R^T e_x = (0, -1, 0).
  EXPECT_LT((b.world_from_cam.linear().col(0) - Eigen::Vector3d(0, -1, 0)).norm(), 1e-15);
  const Eigen::Quaterniond qb(0.7071067811865476, 0, 0, 0.7071067811865476);
  const Eigen::Vector3d far_point(3, -4, 20);
  const auto pb = ProjectToPixel(b, far_point);
  ASSERT_TRUE(pb);
  EXPECT_LT(
      (*pb - (ColmapPinholeProject(qb, Eigen::Vector3d(1, 2, 3), 500, 510, 330, 250, far_point) -
              Eigen::Vector2d(0.5, 0.5)))
          .norm(),
      1e-9);

  // c: SIMPLE_RADIAL k = -0.1; 180 degrees about x, t = (0,0,10): nadir camera at z = 10.
  const Camera& c = sequence.views[2].camera;
  EXPECT_EQ(c.intrinsics.distortion, (std::vector<double>{-0.1, 0, 0, 0}));
  EXPECT_LT((CameraCenter(c) - Eigen::Vector3d(0, 0, 10)).norm(), 1e-15);
  EXPECT_LT((OpticalAxis(c) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-15);

  // d: RADIAL k1 k2.
  EXPECT_EQ(sequence.views[3].camera.intrinsics.distortion,
            (std::vector<double>{-0.1, 0.02, 0, 0}));
  EXPECT_DOUBLE_EQ(sequence.views[3].camera.intrinsics.cx, 30.5);
  // e: OPENCV fx fy cx cy k1 k2 p1 p2.
  const Camera& e = sequence.views[4].camera;
  EXPECT_EQ(e.intrinsics.distortion, (std::vector<double>{-0.2, 0.05, 0.001, -0.002}));
  EXPECT_DOUBLE_EQ(e.intrinsics.fx, 52);
  EXPECT_DOUBLE_EQ(e.intrinsics.cx, 32);
  EXPECT_DOUBLE_EQ(e.intrinsics.cy, 23);
}

void ExpectSameSequence(const Sequence& a, const Sequence& b, double tolerance) {
  ASSERT_EQ(a.views.size(), b.views.size());
  for (size_t i = 0; i < a.views.size(); ++i) {
    SCOPED_TRACE(a.views[i].id);
    EXPECT_EQ(a.views[i].id, b.views[i].id);
    EXPECT_EQ(a.views[i].image.filename(), b.views[i].image.filename());
    const Camera& ca = a.views[i].camera;
    const Camera& cb = b.views[i].camera;
    EXPECT_EQ(ca.width, cb.width);
    EXPECT_EQ(ca.height, cb.height);
    EXPECT_NEAR(ca.intrinsics.fx, cb.intrinsics.fx, tolerance);
    EXPECT_NEAR(ca.intrinsics.fy, cb.intrinsics.fy, tolerance);
    EXPECT_NEAR(ca.intrinsics.cx, cb.intrinsics.cx, tolerance);
    EXPECT_NEAR(ca.intrinsics.cy, cb.intrinsics.cy, tolerance);
    const auto ka = PaddedDistortion(ca.intrinsics.distortion);
    const auto kb = PaddedDistortion(cb.intrinsics.distortion);
    for (int k = 0; k < kMaxDistortion; ++k) EXPECT_NEAR(ka[k], kb[k], tolerance);
    EXPECT_LT((ca.world_from_cam.matrix() - cb.world_from_cam.matrix()).cwiseAbs().maxCoeff(),
              tolerance);
  }
}

bool HaveColmap() { return std::system("command -v colmap > /dev/null 2>&1") == 0; }

TEST(Colmap, BinaryModelWrittenByColmap) {
  if (!HaveColmap()) GTEST_SKIP() << "colmap is not installed (Debian package colmap); skipping";
  testing::TempDir dir;
  const std::string command = "QT_QPA_PLATFORM=offscreen colmap model_converter --input_path '" +
                              kTextModel.string() + "' --output_path '" + dir.path().string() +
                              "' --output_type BIN > /dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  ASSERT_TRUE(fs::exists(dir / "cameras.bin"));
  const Sequence text = ImportColmap(kTextModel, NoFileCheck(kTextModel));
  const Sequence binary = ImportColmap(dir.path(), NoFileCheck(kTextModel));
  // COLMAP normalises quaternions and writes doubles: equal to rounding.
  ExpectSameSequence(text, binary, 1e-12);
}

TEST(Colmap, SparsePointsFromTextAndBinaryModels) {
  testing::TempDir dir;
  fs::copy(kTextModel, dir / "text");
  testing::WriteText(dir / "text/points3D.txt",
                     "# 3D point list with one line of data per point:\n"
                     "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
                     "4 1.5 -2 30 255 0 0 0.5\n"
                     "9 -0.25 1e-3 29.75 0 255 0 1.25\n"
                     "12 7 8 31 0 0 255 0.75\n");
  const std::vector<Eigen::Vector3d> expected = {{1.5, -2, 30}, {-0.25, 1e-3, 29.75}, {7, 8, 31}};
  EXPECT_EQ(ImportColmap(dir / "text", NoFileCheck(kTextModel)).sparse_points, expected);
  testing::WriteText(dir / "text/points3D.txt", "4 1.5 -2 nan 255 0 0 0.5\n");
  EXPECT_CONTAINS(ImportError(dir / "text", NoFileCheck(kTextModel)), "points3D.txt:1: Z");
  if (!HaveColmap()) GTEST_SKIP() << "colmap is not installed (Debian package colmap); skipping";
  testing::WriteText(
      dir / "text/points3D.txt",
      "4 1.5 -2 30 255 0 0 0.5\n9 -0.25 1e-3 29.75 0 255 0 1.25\n12 7 8 31 0 0 255 0.75\n");
  fs::create_directories(dir / "bin");
  const std::string command = "QT_QPA_PLATFORM=offscreen colmap model_converter --input_path '" +
                              (dir / "text").string() + "' --output_path '" +
                              (dir / "bin").string() + "' --output_type BIN > /dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  std::vector<Eigen::Vector3d> binary =
      ImportColmap(dir / "bin", NoFileCheck(kTextModel)).sparse_points;
  // COLMAP writes its points in its own order.
  const auto less = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  std::vector<Eigen::Vector3d> sorted = expected;
  std::sort(binary.begin(), binary.end(), less);
  std::sort(sorted.begin(), sorted.end(), less);
  EXPECT_EQ(binary, sorted);
  fs::resize_file(dir / "bin/points3D.bin", fs::file_size(dir / "bin/points3D.bin") - 3);
  EXPECT_CONTAINS(ImportError(dir / "bin", NoFileCheck(kTextModel)),
                  "points3D.bin: truncated at byte");
}

TEST(Colmap, SparsePointsAreSubsampledEvenlyAndFilesAreBounded) {
  testing::TempDir dir;
  fs::copy(kTextModel, dir / "text");
  // 45000 points: every third is kept, from the first (15000 <= kMaxSparsePoints).
  std::string points = "# 45000 points\n";
  for (int i = 0; i < 45000; ++i) {
    points += std::to_string(i + 1) + " " + std::to_string(i) + " 0 1 0 0 0 0.5\n";
  }
  testing::WriteText(dir / "text/points3D.txt", points);
  const Sequence sequence = ImportColmap(dir / "text", NoFileCheck(kTextModel));
  ASSERT_EQ(sequence.sparse_points.size(), 15000u);
  for (size_t k = 0; k < sequence.sparse_points.size(); ++k) {
    ASSERT_EQ(sequence.sparse_points[k].x(), 3.0 * k) << k;
  }
  // A binary model file is read whole: one beyond the limit is refused before reading.
  fs::create_directories(dir / "bin");
  testing::WriteText(dir / "bin/cameras.bin", "");
  testing::WriteText(dir / "bin/images.bin", "");
  fs::resize_file(dir / "bin/cameras.bin", kMaxColmapBinaryBytes + 1);  // sparse: no disk used
  EXPECT_CONTAINS(ImportError(dir / "bin", NoFileCheck(kTextModel)),
                  "cameras.bin: larger than 4294967296 bytes");
}

TEST(Colmap, WriterRoundTrip) {
  testing::TempDir dir;
  const Sequence original = ImportColmap(kTextModel, NoFileCheck());
  WriteColmapText(original, kTextModel, dir / "model");
  const Sequence back = ImportColmap(dir / "model", NoFileCheck(kTextModel));
  ExpectSameSequence(original, back, 1e-12);
}

TEST(Colmap, TruncatedBinary) {
  if (!HaveColmap()) GTEST_SKIP() << "colmap is not installed (Debian package colmap); skipping";
  testing::TempDir dir;
  const std::string command = "QT_QPA_PLATFORM=offscreen colmap model_converter --input_path '" +
                              kTextModel.string() + "' --output_path '" + dir.path().string() +
                              "' --output_type BIN > /dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  fs::resize_file(dir / "images.bin", fs::file_size(dir / "images.bin") - 5);
  EXPECT_CONTAINS(ImportError(dir.path()), "images.bin: truncated at byte");
}

TEST(Colmap, ImagesMustExistAndMatch) {
  testing::TempDir dir;
  fs::copy(kTextModel, dir / "sparse");
  // Missing: the error names images.txt's line.
  EXPECT_CONTAINS(ImportError(dir / "sparse", ColmapImportOptions()),
                  "images.txt:5 (image 10).image: file not found");
  // Found in ../images (COLMAP's project layout), sizes checked.
  const std::vector<std::pair<std::string, cv::Size>> files = {{"a_identity.png", {640, 480}},
                                                               {"b_rotz90.png", {640, 480}},
                                                               {"c_nadir.png", {64, 48}},
                                                               {"d_radial.png", {64, 48}},
                                                               {"e_opencv.png", {64, 40}}};
  fs::create_directories(dir / "images");
  for (const auto& [name, size] : files) {
    io::WriteImage(dir / "images" / name, cv::Mat(size, CV_8UC3, cv::Scalar::all(0)),
                   io::PixelType::kUint8);
  }
  EXPECT_CONTAINS(ImportError(dir / "sparse", ColmapImportOptions()),
                  "e_opencv.png is 64x40 but the camera is 64x48");
  io::WriteImage(dir / "images/e_opencv.png", cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(0)),
                 io::PixelType::kUint8);
  const Sequence sequence = ImportColmap(dir / "sparse");
  EXPECT_EQ(sequence.views[0].image, (dir.path() / "images/a_identity.png").lexically_normal());
}

TEST(Colmap, BadInput) {
  testing::TempDir dir;
  const auto model = [&](const std::string& cameras, const std::string& images) {
    testing::WriteText(dir / "m/cameras.txt", cameras);
    testing::WriteText(dir / "m/images.txt", images);
    return ImportError(dir / "m");
  };
  const std::string image = "1 1 0 0 0 0 0 0 1 x.png\n\n";
  EXPECT_CONTAINS(model("1 OPENCV_FISHEYE 10 10 5 5 5 5 0 0 0 0\n", image),
                  "cameras.txt:1 (camera 1): MODEL: camera model OPENCV_FISHEYE is not supported");
  EXPECT_CONTAINS(model("1 PINHOLE 10 10 5 5 5\n", image),
                  "cameras.txt:1: PARAMS: PINHOLE needs 4 parameters, got 3");
  EXPECT_CONTAINS(model("# c\n1 PINHOLE 10 10 5 5 abc 5\n", image),
                  "cameras.txt:2: PARAMS[2]: expected a finite number, got \"abc\"");
  EXPECT_CONTAINS(model("1 PINHOLE 10 10 5 5 5 5\n", "1 1 0 0 0 0 0 0 2 x.png\n\n"),
                  "images.txt:1 (image 1): CAMERA_ID: no camera 2");
  EXPECT_CONTAINS(model("1 PINHOLE 10 10 -5 5 5 5\n", image),
                  "cameras.txt:1 (camera 1) intrinsics.fx: must be > 0");
  EXPECT_CONTAINS(model("1 PINHOLE 10 10 5 5 5 5\n", "1 0 0 0 0 0 0 0 1 x.png\n\n"),
                  "images.txt:1 (image 1): quaternion: zero quaternion");
  EXPECT_CONTAINS(model("1 PINHOLE 10 10 5 5 5 5\n", "1 1 0 0 0 0 0 1 x.png\n\n"),
                  "images.txt:1: expected IMAGE_ID");
  EXPECT_CONTAINS(model("1 PINHOLE 10 10 5 5 5 5\n1 PINHOLE 10 10 5 5 5 5\n", image),
                  "duplicate camera id");
  EXPECT_CONTAINS(ImportError(dir / "absent"), "not a folder");
  fs::create_directories(dir / "empty");
  EXPECT_CONTAINS(ImportError(dir / "empty"), "no COLMAP model");
}

}  // namespace
}  // namespace rayspace::calib

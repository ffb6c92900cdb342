#include "calib/sequence.h"

#include <cmath>

#include <gtest/gtest.h>

#include "base/error.h"
#include "io/image_io.h"
#include "io/json_io.h"
#include "tests/calib/test_util.h"

namespace rayspace::calib {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

void WritePng(const fs::path& path, int width, int height) {
  fs::create_directories(path.parent_path());
  io::WriteImage(path, cv::Mat(height, width, CV_8UC3, cv::Scalar(10, 20, 30)),
                 io::PixelType::kUint8);
}

// A valid two-view sequence JSON whose images exist in `dir`.
json ValidJson(const fs::path& dir) {
  WritePng(dir / "images/a.png", 64, 48);
  WritePng(dir / "images/b.png", 64, 48);
  json view = {{"id", "a"},
               {"image", "images/a.png"},
               {"width", 64},
               {"height", 48},
               {"intrinsics",
                {{"fx", 50.0},
                 {"fy", 50.0},
                 {"cx", 31.5},
                 {"cy", 23.5},
                 {"skew", 0.0},
                 {"distortion", {0.01, 0.0, 0.0, 0.0}}}},
               {"world_from_cam", {{1, 0, 0, 1}, {0, -1, 0, 2}, {0, 0, -1, 80}, {0, 0, 0, 1}}}};
  json second = view;
  second["id"] = "b";
  second["image"] = "images/b.png";
  return json{{"version", 1},
              {"kind", "flight_path"},
              {"metadata", {{"note", "x"}}},
              {"views", {view, second}}};
}

// Loads `root` written to dir/views.json and returns the InputError message.
std::string LoadError(const testing::TempDir& dir, const json& root,
                      const LoadOptions& options = {}) {
  io::WriteJsonFileAtomic(dir / "views.json", root);
  try {
    LoadSequence(dir / "views.json", options);
  } catch (const InputError& error) {
    return error.what();
  }
  return "(no error)";
}

TEST(Sequence, LoadsValidFile) {
  testing::TempDir dir;
  io::WriteJsonFileAtomic(dir / "views.json", ValidJson(dir.path()));
  const Sequence sequence = LoadSequence(dir / "views.json");
  EXPECT_EQ(sequence.kind, SequenceKind::kFlightPath);
  ASSERT_EQ(sequence.views.size(), 2u);
  const View& view = sequence.views[0];
  EXPECT_EQ(view.id, "a");
  EXPECT_TRUE(view.image.is_absolute());
  EXPECT_EQ(view.image, (dir.path() / "images/a.png").lexically_normal());
  EXPECT_EQ(view.camera.width, 64);
  EXPECT_DOUBLE_EQ(view.camera.intrinsics.cx, 31.5);
  EXPECT_EQ(view.camera.intrinsics.distortion.size(), 4u);
  // Nadir camera at (1, 2, 80): optical axis -z.
  EXPECT_LT((CameraCenter(view.camera) - Eigen::Vector3d(1, 2, 80)).norm(), 1e-15);
  EXPECT_LT((OpticalAxis(view.camera) + Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_EQ(sequence.metadata["note"], "x");
}

TEST(Sequence, SaveLoadRoundTripIsExact) {
  testing::TempDir dir;
  io::WriteJsonFileAtomic(dir / "in.json", ValidJson(dir.path()));
  Sequence sequence = LoadSequence(dir / "in.json");
  std::mt19937 rng(5);
  sequence.views[1].camera.world_from_cam.linear() = testing::RandomRotation(rng);
  sequence.views[1].camera.world_from_cam.translation() = Eigen::Vector3d(0.1, 1e5, -3e-7);
  sequence.views[1].camera.intrinsics.distortion = {0.1,  -0.2, 0.001, 0.002,
                                                    0.03, 0.1,  0.01,  0.001};
  sequence.views[1].depth = dir / "depth/b.exr";
  sequence.kind = SequenceKind::kTurntable;
  sequence.turntable = Turntable{Eigen::Vector3d(1, 2, 3), Eigen::Vector3d::UnitZ()};
  fs::create_directories(dir / "out");
  SaveSequence(sequence, dir / "out/views.json");
  // Paths are stored relative to the file.
  const json written = io::ReadJsonFile(dir / "out/views.json");
  EXPECT_EQ(written["views"][0]["image"], "../images/a.png");
  EXPECT_EQ(written["version"], 1);
  EXPECT_EQ(written["kind"], "turntable");
  const Sequence back = LoadSequence(dir / "out/views.json", {.check_files = false});
  ASSERT_EQ(back.views.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.views[i].image, sequence.views[i].image);
    EXPECT_EQ(back.views[i].id, sequence.views[i].id);
    EXPECT_EQ(back.views[i].camera.intrinsics.distortion,
              sequence.views[i].camera.intrinsics.distortion);
    // 17 significant digits in JSON: the pose comes back to rounding (the
    // projection onto the nearest rotation moves it by ~1e-16).
    EXPECT_LT((back.views[i].camera.world_from_cam.matrix() -
               sequence.views[i].camera.world_from_cam.matrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-15 * 1e5);
  }
  EXPECT_EQ(*back.views[1].depth, *sequence.views[1].depth);
  ASSERT_TRUE(back.turntable);
  EXPECT_EQ(back.turntable->center, Eigen::Vector3d(1, 2, 3));
}

TEST(Sequence, SixteenNumberMatrixAndDefaults) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root.erase("version");
  root.erase("kind");
  root["views"][0].erase("id");
  root["views"][0]["intrinsics"].erase("skew");
  root["views"][0]["intrinsics"].erase("distortion");
  root["views"][0]["world_from_cam"] = {1, 0, 0, 1, 0, -1, 0, 2, 0, 0, -1, 80, 0, 0, 0, 1};
  io::WriteJsonFileAtomic(dir / "views.json", root);
  const Sequence sequence = LoadSequence(dir / "views.json");
  EXPECT_EQ(sequence.kind, SequenceKind::kUnordered);
  EXPECT_EQ(sequence.views[0].id, "0");
  EXPECT_TRUE(sequence.views[0].camera.intrinsics.distortion.empty());
  EXPECT_LT((CameraCenter(sequence.views[0].camera) - Eigen::Vector3d(1, 2, 80)).norm(), 1e-15);
}

// --- One test per validation rule ---------------------------------------------

TEST(Sequence, SparsePointsRoundTripAndAreChecked) {
  testing::TempDir dir;
  io::WriteJsonFileAtomic(dir / "in.json", ValidJson(dir.path()));
  Sequence sequence = LoadSequence(dir / "in.json");
  EXPECT_TRUE(sequence.sparse_points.empty());
  EXPECT_FALSE(SequenceToJson(sequence, dir.path()).contains("sparse_points"));
  sequence.sparse_points = {{1, 2, 3}, {-4.25, 1e-9, 7e8}};
  SaveSequence(sequence, dir / "out.json");
  EXPECT_EQ(LoadSequence(dir / "out.json").sparse_points, sequence.sparse_points);

  json root = ValidJson(dir.path());
  root["sparse_points"] = json::array({json::array({1, 2, 3}), json::array({1, "x", 3})});
  EXPECT_CONTAINS(LoadError(dir, root), "sparse_points[1][1]");
  root["sparse_points"] = json::array({json::array({1, 2})});
  EXPECT_CONTAINS(LoadError(dir, root), "sparse_points[0]");
  root["sparse_points"] = json::array();
  for (size_t i = 0; i <= kMaxSparsePoints; ++i) root["sparse_points"].push_back({0, 0, 0});
  EXPECT_CONTAINS(LoadError(dir, root), "sparse_points: at most 20000 points");
  sequence.sparse_points[1].y() = std::nan("");
  EXPECT_THROW(SaveSequence(sequence, dir / "nan.json"), InputError);
  EXPECT_FALSE(fs::exists(dir / "nan.json"));
}

TEST(SequenceValidation, MissingImageFile) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][1]["image"] = "images/missing.png";
  const std::string error = LoadError(dir, root);
  EXPECT_CONTAINS(error, "views.json: views[1].image: file not found");
  // ...unless the caller will write the images afterwards.
  EXPECT_EQ(LoadError(dir, root, {.check_files = false}), "(no error)");
}

TEST(SequenceValidation, MissingDepthFile) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][0]["depth"] = "depth/a.exr";
  EXPECT_CONTAINS(LoadError(dir, root), "views[0].depth: file not found");
}

TEST(Sequence, ConfidenceRoundTripsAndIsChecked) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  // Without "confidence" (older files): none.
  testing::WriteText(dir / "views.json", root.dump());
  EXPECT_FALSE(LoadSequence(dir / "views.json").views[0].confidence);
  // With it: resolved, size-checked and written back relative.
  io::WriteImage(dir / "confidence/a.exr", cv::Mat(48, 64, CV_32FC1, cv::Scalar(0.5)),
                 io::PixelType::kFloat);
  root["views"][0]["confidence"] = "confidence/a.exr";
  testing::WriteText(dir / "views.json", root.dump());
  const Sequence sequence = LoadSequence(dir / "views.json");
  ASSERT_TRUE(sequence.views[0].confidence);
  EXPECT_EQ(*sequence.views[0].confidence, (dir.path() / "confidence/a.exr").lexically_normal());
  EXPECT_EQ(SequenceToJson(sequence, dir.path())["views"][0]["confidence"], "confidence/a.exr");
  EXPECT_FALSE(SequenceToJson(sequence, dir.path())["views"][1].contains("confidence"));
  root["views"][1]["confidence"] = "confidence/missing.exr";
  EXPECT_CONTAINS(LoadError(dir, root), "views[1].confidence: file not found");
}

TEST(SequenceValidation, MissingField) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][1]["intrinsics"].erase("fy");
  EXPECT_CONTAINS(LoadError(dir, root), "views.json: views[1].intrinsics.fy: missing");
  root = ValidJson(dir.path());
  root.erase("views");
  EXPECT_CONTAINS(LoadError(dir, root), "views.json: views: missing");
}

TEST(SequenceValidation, NonFiniteIntrinsics) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][0]["intrinsics"]["cx"] = "nan";
  EXPECT_CONTAINS(LoadError(dir, root), "views[0].intrinsics.cx: expected a finite number");
  root = ValidJson(dir.path());
  root["views"][0]["intrinsics"]["distortion"][2] = nullptr;
  EXPECT_CONTAINS(LoadError(dir, root),
                  "views[0].intrinsics.distortion[2]: expected a finite number");
}

TEST(SequenceValidation, NonPositiveFocal) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][1]["intrinsics"]["fx"] = -1;
  EXPECT_CONTAINS(LoadError(dir, root), "views.json: views[1].intrinsics.fx: must be > 0, got -1");
  root = ValidJson(dir.path());
  root["views"][0]["intrinsics"]["fy"] = 0;
  EXPECT_CONTAINS(LoadError(dir, root), "views[0].intrinsics.fy: must be > 0, got 0");
}

TEST(SequenceValidation, PrincipalPointFarOutside) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][0]["intrinsics"]["cx"] = 500;  // width 64
  EXPECT_CONTAINS(LoadError(dir, root), "views[0].intrinsics.cx: principal point far outside");
  root = ValidJson(dir.path());
  root["views"][0]["intrinsics"]["cy"] = -0.5 - 48;  // normalised-units mistake would be ~0.5
  EXPECT_CONTAINS(LoadError(dir, root), "views[0].intrinsics.cy: principal point far outside");
  // Off-centre but plausible is fine.
  root = ValidJson(dir.path());
  root["views"][0]["intrinsics"]["cx"] = 70;
  EXPECT_EQ(LoadError(dir, root), "(no error)");
}

TEST(SequenceValidation, BadDistortionSize) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][0]["intrinsics"]["distortion"] = {0.1, 0.2};
  EXPECT_CONTAINS(LoadError(dir, root), "views[0].intrinsics.distortion: expected 0, 4, 5 or 8");
}

TEST(SequenceValidation, BadImageSize) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][1]["width"] = 0;
  EXPECT_CONTAINS(LoadError(dir, root), "views[1].width: must be in 1..65536, got 0");
}

TEST(SequenceValidation, NonOrthonormalRotation) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][1]["world_from_cam"][0][0] = 1.01;
  EXPECT_CONTAINS(LoadError(dir, root), "views[1].world_from_cam: rotation is not orthonormal");
  // Scaled rotation (a similarity, not rigid) is rejected too.
  root = ValidJson(dir.path());
  root["views"][0]["world_from_cam"] = {{2, 0, 0, 0}, {0, 2, 0, 0}, {0, 0, 2, 0}, {0, 0, 0, 1}};
  EXPECT_CONTAINS(LoadError(dir, root), "views[0].world_from_cam: rotation is not orthonormal");
  // Rotations printed with 7 digits by other tools are accepted.
  root = ValidJson(dir.path());
  const double c = 0.7071068, s = 0.7071068;
  root["views"][0]["world_from_cam"] = {{c, -s, 0, 0}, {s, c, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  EXPECT_EQ(LoadError(dir, root), "(no error)");
}

TEST(SequenceValidation, Reflection) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][0]["world_from_cam"] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, -1, 0}, {0, 0, 0, 1}};
  EXPECT_CONTAINS(LoadError(dir, root), "views[0].world_from_cam: rotation is a reflection");
}

TEST(SequenceValidation, BottomRow) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][0]["world_from_cam"][3] = {0, 0, 1, 1};
  EXPECT_CONTAINS(LoadError(dir, root), "views[0].world_from_cam: last row must be [0, 0, 0, 1]");
  root["views"][0]["world_from_cam"] = {1, 2, 3};
  EXPECT_CONTAINS(LoadError(dir, root), "views[0].world_from_cam: expected a 4x4");
}

TEST(SequenceValidation, DuplicateIds) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["views"][1]["id"] = "a";
  EXPECT_CONTAINS(LoadError(dir, root), "views.json: views[1].id: duplicate id \"a\"");
}

TEST(SequenceValidation, ImageSizeDisagreesWithCamera) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  WritePng(dir / "images/b.png", 60, 48);
  EXPECT_CONTAINS(LoadError(dir, root), "views[1].image: b.png is 60x48 but the camera is 64x48");
}

TEST(SequenceValidation, VersionAndKind) {
  testing::TempDir dir;
  json root = ValidJson(dir.path());
  root["version"] = 2;
  EXPECT_CONTAINS(LoadError(dir, root), "views.json: version: unsupported version 2");
  root = ValidJson(dir.path());
  root["kind"] = "spiral";
  EXPECT_CONTAINS(LoadError(dir, root), "views.json: kind: expected \"flight_path\"");
  root = ValidJson(dir.path());
  root["kind"] = "turntable";
  EXPECT_CONTAINS(LoadError(dir, root), "views.json: turntable: missing");
  root["turntable"] = {{"center", {0, 0, 0}}, {"axis", {0, 0, 0}}};
  EXPECT_CONTAINS(LoadError(dir, root), "views.json: turntable.axis: must not be zero");
}

TEST(SequenceValidation, NotJson) {
  testing::TempDir dir;
  testing::WriteText(dir / "views.json", "{\"views\": [");
  EXPECT_THROW(LoadSequence(dir / "views.json"), InputError);
  EXPECT_THROW(LoadSequence(dir / "absent.json"), InputError);
}

TEST(Sequence, SaveRejectsInvalidAndLeavesNoFile) {
  testing::TempDir dir;
  Sequence sequence;
  View view;
  view.id = "x";
  view.image = dir / "x.png";
  view.camera.width = 10;
  view.camera.height = 10;
  view.camera.intrinsics = {-5, 5, 4.5, 4.5, 0, {}};
  sequence.views.push_back(view);
  EXPECT_THROW(SaveSequence(sequence, dir / "views.json"), InputError);
  EXPECT_FALSE(fs::exists(dir / "views.json"));
}

TEST(Sequence, ExampleFileLoads) {
  const fs::path example = fs::path(RAYSPACE_SOURCE_DIR) / "examples/sequences/flight_example.json";
  const Sequence sequence = LoadSequence(example, {.check_files = false});
  EXPECT_EQ(sequence.kind, SequenceKind::kFlightPath);
  EXPECT_GE(sequence.views.size(), 3u);
}

TEST(Sequence, ViewsForCameras) {
  std::vector<Camera> cameras(3);
  const auto views = ViewsForCameras(cameras, "/data/run", true);
  ASSERT_EQ(views.size(), 3u);
  EXPECT_EQ(views[2].id, "000002");
  EXPECT_EQ(views[2].image, fs::path("/data/run/images/000002.png"));
  EXPECT_EQ(*views[2].depth, fs::path("/data/run/depth/000002.exr"));
}

TEST(Sequence, ImportedViewIdsOneRule) {
  // The file name without its extension, like the generated views' ids.
  EXPECT_EQ(ImportedViewIds({"000002.png", "images/000003.jpg", "./train/r_0"}, "f"),
            (std::vector<std::string>{"000002", "000003", "r_0"}));
  // Shared file names: every id is the path without its extension and "./".
  EXPECT_EQ(ImportedViewIds({"./cam1/0001.png", "cam2/0001.png", "x.png"}, "f"),
            (std::vector<std::string>{"cam1/0001", "cam2/0001", "x"}));
  EXPECT_THROW(ImportedViewIds({"a.png", "a.jpg"}, "f"), InputError);
}

}  // namespace
}  // namespace rayspace::calib

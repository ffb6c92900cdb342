// The `rayspace glc classify` and `rayspace glc project` contracts, run through the
// built executable.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <unistd.h>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "glc/classify.h"
#include "glc/io/classify_json.h"
#include "glc/ray.h"
#include "tests/run_rayspace.h"

namespace {

namespace fs = std::filesystem;

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("rayspace_glc_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path Write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path;
  }
  static std::string Read(const fs::path& path) {
    return rayspace::test_support::ReadWholeFile(path);
  }
  rayspace::test_support::RayspaceRun Rayspace(const std::string& arguments) {
    return rayspace::test_support::RunRayspace(arguments, dir_);
  }
  // Exit 2, exactly one stderr line containing every needle, nothing on stdout.
  void ExpectInputError(const std::string& json_text, const std::vector<std::string>& needles,
                        const std::string& subcommand = "classify") {
    const fs::path input = Write("bad.json", json_text);
    const fs::path output = dir_ / "result.json";
    const rayspace::test_support::RayspaceRun run =
        Rayspace("glc " + subcommand + " '" + input.string() + "' -o '" + output.string() + "'");
    EXPECT_EQ(run.code, 2) << json_text << "\n" << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    for (const std::string& needle : needles) {
      EXPECT_NE(run.err.find(needle), std::string::npos)
          << "'" << needle << "' not in: " << run.err;
    }
    EXPECT_TRUE(run.out.empty());
    EXPECT_FALSE(fs::exists(output)) << "partial output left behind";
  }

  fs::path dir_;
};

const char* kGood = R"({"rays": [[0,0,0,0],[2,0,1,0],[1,2,0,1]]})";

TEST_F(CliTest, AllTypesExampleKeepsOrderAndShape) {
  const rayspace::test_support::RayspaceRun run = Rayspace(
      std::string("glc classify '") + RAYSPACE_SOURCE_DIR + "/examples/glc/all_types.json'");
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json out = nlohmann::json::parse(run.out);
  ASSERT_TRUE(out.is_array());
  const std::vector<std::string> expected = {"pinhole",  "orthographic", "pushbroom",
                                             "xslit",    "pencil",       "twisted_orthographic",
                                             "bilinear", "epi"};
  ASSERT_EQ(out.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(out[i]["type"], expected[i]);
  EXPECT_EQ(out[0]["center"].size(), 3u);
  EXPECT_FALSE(out[0].contains("slits"));
  EXPECT_EQ(out[1]["direction"].size(), 3u);
  EXPECT_EQ(out[2]["slits"].size(), 1u);
  EXPECT_EQ(out[3]["slits"].size(), 2u);
  EXPECT_EQ(out[3]["slits"][0]["point"].size(), 3u);
  EXPECT_EQ(out[3]["slits"][0]["direction"].size(), 3u);
  EXPECT_EQ(out[4]["slits"].size(), 1u);
  for (size_t i = 5; i < 8; ++i) {
    EXPECT_FALSE(out[i].contains("slits") || out[i].contains("center") ||
                 out[i].contains("direction"));
  }
  // The pinhole example's rays start at (0, 0, 2): its centre, in input coordinates.
  EXPECT_NEAR(out[0]["center"][2].get<double>(), 2.0, 1e-12);
}

TEST_F(CliTest, ObjectInObjectOutFromStdinAndOutputFile) {
  const fs::path input = Write("one.json", kGood);
  rayspace::test_support::RayspaceRun run = Rayspace("glc classify - < '" + input.string() + "'");
  ASSERT_EQ(run.code, 0) << run.err;
  nlohmann::json out = nlohmann::json::parse(run.out);
  ASSERT_TRUE(out.is_object());
  EXPECT_EQ(out["type"], "pencil");
  const fs::path output = dir_ / "out.json";
  run = Rayspace("glc classify '" + input.string() + "' --details -o '" + output.string() + "'");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_TRUE(run.out.empty());
  out = nlohmann::json::parse(Read(output));
  EXPECT_EQ(out["type"], "pencil");
  EXPECT_EQ(out["roots"].size(), 1u);
  EXPECT_TRUE(out["decisions"].contains("double_root"));
  EXPECT_LE(out["decisions"]["double_root"]["margin"].get<double>(), 1.0);
}

TEST_F(CliTest, WorldRaysWithNormalAreInInputCoordinates) {
  // Three rays through (5, -3, 7) with tilted planes: the centre comes back in world.
  const char* text = R"({"normal": [0.3, 0.1, 1],
    "rays": [{"origin": [5, -3, 7], "direction": [0.1, 0.2, 1]},
             {"origin": [6, -3, 12], "direction": [0.2, 0, 1]},
             {"origin": [5, -3, 7], "direction": [0, 0.1, 1]}]})";
  const rayspace::test_support::RayspaceRun run =
      Rayspace("glc classify '" + Write("w.json", text).string() + "'");
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json out = nlohmann::json::parse(run.out);
  EXPECT_EQ(out["type"], "pinhole");
  EXPECT_NEAR(out["center"][0].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(out["center"][1].get<double>(), -3.0, 1e-9);
  EXPECT_NEAR(out["center"][2].get<double>(), 7.0, 1e-9);
}

TEST_F(CliTest, InvalidInputExitsTwoWithOneLineNamingTheCase) {
  // Every message is checked in-process (classify_json_test.cc); here the process
  // contract: exit code 2, one stderr line, no (partial) output file.
  ExpectInputError("[{\"rays\": [[0,0,0,0]", {"invalid JSON"});
  ExpectInputError(R"({"rays": [[0,0,0,0],[1,0,1,0],[1,1,1e999,1]]})", {"1e999", "finite"});
  ExpectInputError(std::string("[") + kGood + "," + kGood +
                       R"(, {"rays": [{"origin": [0,0,0], "direction": [0,0,1]},
                                {"origin": [1,0,0], "direction": [1,0,0]},
                                {"origin": [0,1,0], "direction": [0,0,1]}]}])",
                   {"case 2", "rays[1]", "parallel"});
  ExpectInputError(R"([)" + std::string(kGood) + R"(, {"rays": [[0,0,0,0],[1,1,1,1],[2,2,2,2]]}])",
                   {"case 1", "collinear"});
}

// `glc project`.

const std::vector<std::string> kExampleTypes = {"pinhole",  "orthographic", "pushbroom",
                                                "xslit",    "pencil",       "twisted_orthographic",
                                                "bilinear", "epi"};

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

Eigen::Vector3d Vec3(const nlohmann::json& v) {
  return Eigen::Vector3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
}

double PointLineDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& origin,
                         const Eigen::Vector3d& direction) {
  const Eigen::Vector3d d = direction.normalized();
  const Eigen::Vector3d w = p - origin;
  return (w - w.dot(d) * d).norm();
}

fs::path ExampleFile(const std::string& name) {
  return fs::path(RAYSPACE_SOURCE_DIR) / "examples/glc" / (name + ".json");
}

// Every example GLC ships points; the binary's answer agrees with the geometry of
// `glc classify` for the same case. all_types.json holds the eight single-type
// examples in order, so one run covers them all.
TEST_F(CliTest, ProjectEveryExample) {
  const nlohmann::json all = ReadJson(ExampleFile("all_types"));
  ASSERT_EQ(all.size(), kExampleTypes.size());
  for (size_t i = 0; i < kExampleTypes.size(); ++i) {
    EXPECT_EQ(all[i], ReadJson(ExampleFile(kExampleTypes[i]))) << kExampleTypes[i];
  }
  const rayspace::test_support::RayspaceRun run =
      Rayspace("glc project '" + ExampleFile("all_types").string() + "'");
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json out = nlohmann::json::parse(run.out);
  ASSERT_EQ(out.size(), kExampleTypes.size());
  for (size_t t = 0; t < kExampleTypes.size(); ++t) {
    const std::string& type = kExampleTypes[t];
    const nlohmann::json& input = all[t];
    EXPECT_EQ(out[t]["type"], type);
    const rayspace::glc::Glc glc = rayspace::glc::io::GlcFromJson(input, "");
    const rayspace::glc::Classification c = rayspace::glc::Classify(glc);
    const nlohmann::json& projections = out[t]["projections"];
    ASSERT_EQ(projections.size(), input["points"].size()) << type;
    std::map<std::string, int> statuses;
    for (size_t i = 0; i < projections.size(); ++i) {
      const nlohmann::json& p = projections[i];
      EXPECT_EQ(p["point"], input["points"][i]) << type;
      const Eigen::Vector3d point = Vec3(p["point"]);
      ++statuses[p["status"].get<std::string>()];
      if (p["status"] == "unique") {
        const rayspace::glc::Ray expected = rayspace::glc::FromTwoPlane(
            glc.frame, rayspace::glc::RayAt(glc, p["a"].get<double>(), p["b"].get<double>()));
        EXPECT_LT((Vec3(p["ray"]["origin"]) - expected.origin).norm(), 1e-12) << type;
        EXPECT_LT((Vec3(p["ray"]["direction"]) - expected.direction).norm(), 1e-12) << type;
        EXPECT_LT(PointLineDistance(point, expected.origin, expected.direction), 1e-12)
            << type << " point " << i;
        EXPECT_EQ(p.contains("stuv"), !input["rays"][0].is_object()) << type;
      } else if (p["status"] == "singular" && p["on"] == "center") {
        ASSERT_TRUE(c.center.has_value()) << type;
        EXPECT_LT((point - *c.center).norm(), 1e-12) << type;
      } else if (p["status"] == "singular" && p["on"] == "slit") {
        const rayspace::glc::Line& slit = c.slits.at(p["slit"].get<size_t>());
        EXPECT_LT(PointLineDistance(point, slit.point, slit.direction), 1e-12) << type;
      }
    }
    // The examples show every answer their type has.
    const bool has_singular_set = type == "pinhole" || type == "pushbroom" || type == "xslit" ||
                                  type == "pencil" || type == "epi";
    EXPECT_EQ(statuses["unique"] > 0, type != "epi") << type;
    EXPECT_EQ(statuses["singular"] > 0, has_singular_set) << type;
    EXPECT_EQ(statuses["no_ray"] > 0, has_singular_set) << type;
  }
}

// Points sampled on the rays of every example GLC (a, b on a grid, depths away from
// the slits and centre) come back with their (a, b), through the binary.
TEST_F(CliTest, ProjectRoundTripsRaySamplesOfEveryExample) {
  nlohmann::json cases = ReadJson(ExampleFile("all_types"));
  std::vector<std::vector<std::pair<double, double>>> ab(cases.size());
  for (size_t t = 0; t < cases.size(); ++t) {
    nlohmann::json& input = cases[t];
    const rayspace::glc::Glc glc = rayspace::glc::io::GlcFromJson(input, "");
    const rayspace::glc::Classification c = rayspace::glc::Classify(glc);
    input["points"] = nlohmann::json::array();
    for (double a = -1.5; a <= 1.5; a += 0.75) {
      for (double b = -1.5; b <= 1.5; b += 0.75) {
        for (double z : {-2.5, -0.5, 0.25, 0.5, 1.5, 4.0}) {
          bool near_root = false;
          for (int r = 0; r < c.root_count; ++r) near_root |= std::abs(z - c.roots[r]) < 0.1;
          if (near_root) continue;
          const Eigen::Vector4d stuv = rayspace::glc::RayAt(glc, a, b);
          const Eigen::Vector2d xy = stuv.tail<2>() + z * (stuv.head<2>() - stuv.tail<2>());
          const Eigen::Vector3d point =
              rayspace::glc::WorldFromFrame(glc.frame, Eigen::Vector3d(xy.x(), xy.y(), z));
          input["points"].push_back({point.x(), point.y(), point.z()});
          ab[t].emplace_back(a, b);
        }
      }
    }
    ASSERT_GT(ab[t].size(), 100u) << kExampleTypes[t];
  }
  const rayspace::test_support::RayspaceRun run =
      Rayspace("glc project '" + Write("samples.json", cases.dump()).string() + "'");
  ASSERT_EQ(run.code, 0) << run.err;
  const nlohmann::json out = nlohmann::json::parse(run.out);
  ASSERT_EQ(out.size(), cases.size());
  for (size_t t = 0; t < cases.size(); ++t) {
    const std::string& type = kExampleTypes[t];
    const nlohmann::json& projections = out[t]["projections"];
    ASSERT_EQ(projections.size(), ab[t].size());
    double worst = 0;
    for (size_t i = 0; i < ab[t].size(); ++i) {
      if (type == "epi") {  // every ray of an EPI lies in its plane: never unique
        EXPECT_EQ(projections[i]["status"], "singular");
        EXPECT_EQ(projections[i]["on"], "epi_plane");
        continue;
      }
      ASSERT_EQ(projections[i]["status"], "unique") << type << " " << projections[i].dump();
      worst = std::max({worst, std::abs(projections[i]["a"].get<double>() - ab[t][i].first),
                        std::abs(projections[i]["b"].get<double>() - ab[t][i].second)});
    }
    EXPECT_LT(worst, 1e-12) << type;
  }
}

TEST_F(CliTest, ProjectInvalidInputExitsTwoWithOneLine) {
  const std::string rays = R"("rays": [[1,0,2,-1],[-1,0,-2,-2],[2,0,4,1]])";
  ExpectInputError("{" + rays + "}", {"case 0", "points"}, "project");
  ExpectInputError(
      "[{" + rays + R"(, "points": [[0,0,0]]}, {)" + rays + R"(, "points": [[0,0,"x"]]}])",
      {"case 1", "points[0][2]", "finite"}, "project");
  // An existing output is left alone on error.
  const fs::path output = Write("keep.json", "keep");
  const fs::path bad = Write("bad.json", "{" + rays + "}");
  const rayspace::test_support::RayspaceRun run =
      Rayspace("glc project '" + bad.string() + "' -o '" + output.string() + "'");
  EXPECT_EQ(run.code, 2);
  EXPECT_EQ(Read(output), "keep");
}

}  // namespace

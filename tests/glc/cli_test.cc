// The `rayspace glc classify` contract, run through the built executable.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>
#include <algorithm>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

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
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  CommandResult Rayspace(const std::string& arguments) {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string command = std::string("'") + RAYSPACE_BINARY + "' " + arguments + " > '" +
                                out.string() + "' 2> '" + err.string() + "'";
    const int status = std::system(command.c_str());
    CommandResult run;
    run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.out = Read(out);
    run.err = Read(err);
    return run;
  }
  // Exit 2, exactly one stderr line containing every needle, nothing on stdout.
  void ExpectInputError(const std::string& json_text, const std::vector<std::string>& needles) {
    const fs::path input = Write("bad.json", json_text);
    const fs::path output = dir_ / "result.json";
    const CommandResult run = Rayspace("glc classify '" + input.string() + "' -o '" + output.string() + "'");
    EXPECT_EQ(run.exit_code, 2) << json_text << "\n" << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    for (const std::string& needle : needles) {
      EXPECT_NE(run.err.find(needle), std::string::npos) << "'" << needle << "' not in: " << run.err;
    }
    EXPECT_TRUE(run.out.empty());
    EXPECT_FALSE(fs::exists(output)) << "partial output left behind";
  }

  fs::path dir_;
};

const char* kGood = R"({"rays": [[0,0,0,0],[2,0,1,0],[1,2,0,1]]})";

TEST_F(CliTest, AllTypesExampleKeepsOrderAndShape) {
  const CommandResult run = Rayspace(std::string("glc classify '") + RAYSPACE_SOURCE_DIR +
                           "/examples/glc/all_types.json'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json out = nlohmann::json::parse(run.out);
  ASSERT_TRUE(out.is_array());
  const std::vector<std::string> expected = {"pinhole", "orthographic", "pushbroom", "xslit",
                                             "pencil", "twisted_orthographic", "bilinear", "epi"};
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
  CommandResult run = Rayspace("glc classify - < '" + input.string() + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  nlohmann::json out = nlohmann::json::parse(run.out);
  ASSERT_TRUE(out.is_object());
  EXPECT_EQ(out["type"], "pencil");
  const fs::path output = dir_ / "out.json";
  run = Rayspace("glc classify '" + input.string() + "' --details -o '" + output.string() + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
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
  const CommandResult run = Rayspace("glc classify '" + Write("w.json", text).string() + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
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

}  // namespace

// The JSON side of `rayspace glc project`, in-process: shapes, coordinates and one
// error message per kind of invalid input.
#include "glc/io/project_json.h"

#include <gtest/gtest.h>

#include "base/error.h"
#include "tests/glc/json_error_util.h"

namespace rayspace::glc::io {
namespace {

using nlohmann::json;

void ExpectError(const std::string& text, const std::vector<std::string>& needles) {
  testing::ExpectJsonInputError([](const json& input) { ProjectJson(input, "in.json"); }, text,
                                needles);
}

// Rays through the slit {z = 1, y = 0} and the slit {z = 2, x = 0}.
const char* kXslitRays = R"("rays": [[1,0,2,-1],[-1,0,-2,-2],[2,0,4,1]])";

TEST(ProjectJsonTest, XslitPointsInPlaneCoordinates) {
  const auto out = ProjectJson(
      json::parse(std::string("{") + kXslitRays +
                  R"(, "points": [[0.5, 0.5, 0.5], [3, 0, 1], [0, -4, 2], [1, 1, 1], [0, 0, 3]]})"),
      "in.json");
  ASSERT_TRUE(out.is_object());
  EXPECT_EQ(out["type"], "xslit");
  const auto& p = out["projections"];
  ASSERT_EQ(p.size(), 5u);
  // (0.5, 0.5, 0.5): the line through it meeting both slits crosses z=1 at
  // (x, 0) and z=2 at (0, y): x = 1 - ... solved by hand: the ray
  // (0.5,0.5,0.5) + k (dx, dy, 1) with 0.5 + 0.5 dy = 0 and 0.5 + 1.5 dx = 0.
  EXPECT_EQ(p[0]["status"], "unique");
  const double dx = -1.0 / 3.0, dy = -1.0;
  const std::vector<double> expected_stuv = {0.5 + 0.5 * dx, 0.5 + 0.5 * dy, 0.5 - 0.5 * dx,
                                             0.5 - 0.5 * dy};
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(p[0]["stuv"][k].get<double>(), expected_stuv[k], 1e-12);
  EXPECT_NEAR(p[0]["ray"]["origin"][2].get<double>(), 0.0, 1e-15);
  EXPECT_NEAR(p[0]["ray"]["direction"][2].get<double>(), 1.0, 1e-15);
  EXPECT_TRUE(p[0].contains("a") && p[0].contains("b"));
  EXPECT_EQ(p[0]["point"], nlohmann::ordered_json::parse("[0.5, 0.5, 0.5]"));
  EXPECT_EQ(p[1]["status"], "singular");
  EXPECT_EQ(p[1]["on"], "slit");
  EXPECT_EQ(p[1]["slit"], 0);
  EXPECT_EQ(p[2]["on"], "slit");
  EXPECT_EQ(p[2]["slit"], 1);
  EXPECT_EQ(p[3]["status"], "no_ray");
  EXPECT_FALSE(p[3].contains("a") || p[3].contains("ray") || p[3].contains("on"));
  EXPECT_EQ(p[4]["status"], "unique");
}

TEST(ProjectJsonTest, WorldRaysAndArrays) {
  const char* pinhole = R"({"normal": [0, 0, 1], "points": [[0, 0, 2], [0.2, 0, 1], [1, 0, 2]],
    "rays": [{"origin": [0,0,2], "direction": [0,0,-1]},
             {"origin": [0,0,2], "direction": [0.2,0,-1]},
             {"origin": [0,0,2], "direction": [0,0.2,-1]}]})";
  const auto out =
      ProjectJson(json::parse(std::string("[") + pinhole + "," + pinhole + "]"), "in.json");
  ASSERT_TRUE(out.is_array());
  ASSERT_EQ(out.size(), 2u);
  const auto& p = out[1]["projections"];
  EXPECT_EQ(out[1]["type"], "pinhole");
  EXPECT_EQ(p[0]["status"], "singular");
  EXPECT_EQ(p[0]["on"], "center");
  EXPECT_FALSE(p[0].contains("slit"));
  // (0.2, 0, 1) is one unit below the centre along the second generator: a = 0, b = 1.
  EXPECT_EQ(p[1]["status"], "unique");
  EXPECT_NEAR(p[1]["a"].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(p[1]["b"].get<double>(), 1.0, 1e-12);
  EXPECT_FALSE(p[1].contains("stuv"));  // world-ray input: rays only
  EXPECT_EQ(p[2]["status"], "no_ray");
  EXPECT_TRUE(ProjectJson(json::array(), "in.json").empty());
  EXPECT_TRUE(ProjectJson(json::parse(std::string("{") + kXslitRays + R"(, "points": []})"),
                          "in.json")["projections"]
                  .empty());
}

TEST(ProjectJsonTest, EpiPlane) {
  const auto out = ProjectJson(json::parse(R"({"rays": [[1,0,0,0],[-0.5,0,1,0],[2,0,0.5,0]],
      "points": [[0.3, 0, 0.5], [0.3, 0.1, 0.5]]})"),
                               "in.json");
  EXPECT_EQ(out["type"], "epi");
  EXPECT_EQ(out["projections"][0]["on"], "epi_plane");
  EXPECT_EQ(out["projections"][1]["status"], "no_ray");
}

TEST(ProjectJsonTest, InvalidInputNamesCaseAndField) {
  const std::string rays = kXslitRays;
  ExpectError("{" + rays + "}", {"case 0", "points"});
  ExpectError("{" + rays + R"(, "points": [1, 2, 3]})", {"case 0", "points[0]"});
  ExpectError("{" + rays + R"(, "points": [[1, 2]]})", {"points[0]", "3"});
  ExpectError("{" + rays + R"(, "points": [[1, 2, "x"]]})", {"points[0][2]", "finite"});
  ExpectError("{" + rays + R"(, "points": {"a": 1}})", {"points"});
  ExpectError(R"([{"rays": [[0,0,0,0],[1,0,1,0],[0,0,0,1]], "points": []},
                  {"rays": [[0,0,0,0],[1,1,1,1],[2,2,2,2]], "points": [[0,0,0]]}])",
              {"case 1", "collinear"});
  ExpectError(R"({"rays": [[0,0,0,0],[1,0,1,0]], "points": []})", {"rays", "3"});
  ExpectError("3", {"expected a case object"});
}

}  // namespace
}  // namespace rayspace::glc::io

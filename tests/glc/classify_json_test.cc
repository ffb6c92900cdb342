// The JSON side of `rayspace glc classify`, in-process: shapes, coordinates and
// one error message per kind of invalid input.
#include "glc/io/classify_json.h"

#include <gtest/gtest.h>

#include "base/error.h"
#include "tests/glc/json_error_util.h"

namespace rayspace::glc::io {
namespace {

using nlohmann::json;

void ExpectError(const std::string& text, const std::vector<std::string>& needles) {
  testing::ExpectJsonInputError([](const json& input) { ClassifyJson(input, "in.json", {}); }, text,
                                needles);
}

const char* kPencil = R"({"rays": [[0,0,0,0],[2,0,1,0],[1,2,0,1]]})";

TEST(ClassifyJsonTest, SameShapeOut) {
  const auto one = ClassifyJson(json::parse(kPencil), "in.json", {});
  ASSERT_TRUE(one.is_object());
  EXPECT_EQ(one["type"], "pencil");
  EXPECT_FALSE(one.contains("decisions"));
  const auto many = ClassifyJson(json::parse(std::string("[") + kPencil + "," + kPencil + "]"),
                                 "in.json", {.details = true});
  ASSERT_TRUE(many.is_array());
  ASSERT_EQ(many.size(), 2u);
  EXPECT_TRUE(many[1].contains("decisions"));
  EXPECT_TRUE(ClassifyJson(json::array(), "in.json", {}).empty());
}

TEST(ClassifyJsonTest, TwoPlaneRaysAreInInputCoordinates) {
  // Rays through the slit {z = 1, y = 0} and the slit {z = 2, x = 0}.
  const auto out = ClassifyJson(json::parse(R"({"rays": [[1,0,2,-1],[-1,0,-2,-2],[2,0,4,1]]})"),
                                "in.json", {.details = true});
  EXPECT_EQ(out["type"], "xslit");
  EXPECT_NEAR(out["slits"][0]["point"][2].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(out["slits"][1]["point"][2].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(out["roots"][1].get<double>(), 2.0, 1e-12);
}

TEST(ClassifyJsonTest, DefaultNormalIsZ) {
  // Parallel rays tilted in x: orthographic with that direction.
  const auto out = ClassifyJson(json::parse(R"({"rays": [
      {"origin": [0,0,0], "direction": [1,0,1]}, {"origin": [1,0,0], "direction": [2,0,2]},
      {"origin": [0,1,5], "direction": [1,0,1]}]})"),
                                "in.json", {});
  EXPECT_EQ(out["type"], "orthographic");
  EXPECT_NEAR(out["direction"][0].get<double>(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(out["direction"][2].get<double>(), std::sqrt(0.5), 1e-12);
  // With planes whose normal is y the same rays are parallel to the planes.
  ExpectError(R"({"normal": [0,1,0], "rays": [
      {"origin": [0,0,0], "direction": [1,0,1]}, {"origin": [1,0,0], "direction": [2,0,2]},
      {"origin": [0,1,5], "direction": [1,0,1]}]})",
              {"case 0: rays[0]", "parallel"});
}

TEST(ClassifyJsonTest, EveryKindOfInvalidInputNamesCaseAndField) {
  ExpectError(R"([{"rays": [[0,0,0,0],[1,0,1,0]]}])", {"case 0: rays", "3"});
  ExpectError(R"({"rays": [[0,0,0,0],[1,0,1,0],[1,1,1]]})", {"case 0: rays[2]", "4"});
  ExpectError(std::string("[") + kPencil + "," + kPencil +
                  R"(, {"rays": [[0,0,0,0],[1,0,1,0],[1,1,"x",1]]}])",
              {"case 2: rays[2][2]", "finite number"});
  ExpectError(R"({"rays": [[0,0,0,0],[1,0,1,0],[1,1,null,1]]})", {"rays[2][2]", "finite"});
  ExpectError(R"({"rays": [{"origin": [0,0,0], "direction": [0,0,1]},
                           {"origin": [1,0,0], "direction": [1,0,1e-7]},
                           {"origin": [0,1,0], "direction": [0,0,1]}]})",
              {"case 0: rays[1]", "parallel"});
  ExpectError(std::string("[") + kPencil + R"(, {"rays": [[0,0,0,0],[1,1,1,1],[2,2,2,2]]}])",
              {"case 1", "collinear"});
  ExpectError(R"({"rays": [[1,2,3,4],[1,2,3,4],[1,2,3,4]]})", {"case 0", "collinear"});
  ExpectError(R"({"rays": [[0,0,0,0],{"origin": [0,0,0], "direction": [0,0,1]},[1,1,0,1]]})",
              {"case 0: rays[1]", "[s, t, u, v]"});
  ExpectError(R"({"rays": [{"origin": [0,0,0], "direction": [0,0,1]},[1,1,0,1],[1,1,0,1]]})",
              {"case 0: rays[1]", "origin"});
  ExpectError(R"({"normal": [0,0,1], "rays": [[0,0,0,0],[2,0,1,0],[1,2,0,1]]})",
              {"case 0: normal"});
  ExpectError(R"({"rays": [{"origin": [0,0,0], "direction": [0,0,0]},
                           {"origin": [1,0,0], "direction": [0,0,1]},
                           {"origin": [0,1,0], "direction": [0,0,1]}]})",
              {"case 0: rays[0].direction", "non-zero"});
  ExpectError(R"({"rays": [{"origin": [0,0], "direction": [0,0,1]},
                           {"origin": [1,0,0], "direction": [0,0,1]},
                           {"origin": [0,1,0], "direction": [0,0,1]}]})",
              {"case 0: rays[0].origin", "3"});
  ExpectError(R"({"rays": [{"direction": [0,0,1]},
                           {"origin": [1,0,0], "direction": [0,0,1]},
                           {"origin": [0,1,0], "direction": [0,0,1]}]})",
              {"case 0: rays[0].origin", "missing"});
  ExpectError(R"({"normal": [0,0,0], "rays": [{"origin": [0,0,0], "direction": [0,0,1]},
                           {"origin": [1,0,0], "direction": [0,0,1]},
                           {"origin": [0,1,0], "direction": [0,0,1]}]})",
              {"case 0: normal", "non-zero"});
  ExpectError(R"({"ray": []})", {"case 0: rays", "missing"});
  ExpectError(R"([3])", {"case 0", "object"});
  ExpectError(R"("rays")", {"array"});
}

}  // namespace
}  // namespace rayspace::glc::io

// Any world orientation: a y-up flight (ground y = 0, cameras looking along -y)
// rendered with the default plane proxy is covered and accurate, as the same
// flight z-up is; the render summary names the plane it used and warns when the
// views look along a given plane.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>

#include "apps/render_job.h"
#include "base/error.h"
#include "calib/sequence.h"
#include "flight_fixture.h"
#include "io/image_io.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;
using namespace testing;

fs::path WriteLayout(const fs::path& dir, const std::string& radiance) {
  return WritePushbroomLayout(dir, radiance);
}

TEST(Orientation, YUpFlightWithTheDefaultPlaneIsCoveredAndAccurate) {
  for (const auto& [name, world] : {std::pair{"zup", ZUp()}, std::pair{"yup", YUp()}}) {
    const fs::path dir = TempDir(name);
    WriteFlight(dir, world, {-8, 0, 8});
    const Measured m = RenderAndMeasure(dir, world, WriteLayout(dir, R"({"proxy": "plane"})"));
    EXPECT_GE(m.covered, 0.99) << name;
    EXPECT_GE(m.psnr_db, 35) << name;
    const nlohmann::json& plane = m.result.summary.at("proxy").at("plane");
    EXPECT_EQ(plane.at("source"), "cameras") << name;
    const Eigen::Vector3d normal(plane["normal"][0], plane["normal"][1], plane["normal"][2]);
    EXPECT_NEAR(normal.dot(world.up), 1.0, 1e-9) << name;
    EXPECT_TRUE(m.result.summary.value("warnings", nlohmann::json::array()).empty()) << name;
    fs::remove_all(dir);
  }
}

TEST(Orientation, ExplicitPlaneAndPlaneZShorthand) {
  const World world = YUp();
  const fs::path dir = TempDir("explicit");
  WriteFlight(dir, world, {-8, 0, 8});
  const Measured given = RenderAndMeasure(
      dir, world,
      WriteLayout(dir,
                  R"({"proxy": "plane", "plane": {"point": [0, 0, 0], "normal": [0, 2, 0]}})"));
  EXPECT_GE(given.covered, 0.99);
  EXPECT_GE(given.psnr_db, 35);
  EXPECT_EQ(given.result.summary.at("proxy").at("plane").at("source"), "layout");
  // plane_z = 0 is a plane the y-up views look along: warned, mostly uncovered.
  const Measured along =
      RenderAndMeasure(dir, world, WriteLayout(dir, R"({"proxy": "plane", "plane_z": 0})"));
  ASSERT_TRUE(along.result.summary.contains("warnings"));
  EXPECT_NE(
      along.result.summary["warnings"][0].get<std::string>().find("look along the proxy plane"),
      std::string::npos);
  EXPECT_LT(along.covered, 0.9);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::apps

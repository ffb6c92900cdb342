// "views": "auto": the views per ray chosen from the rays the light field answers.
// A pushbroom over flat ground with the plane proxy on the ground: every view
// sees the same colour, so one view suffices; with the proxy plane 6 m above
// the ground the views disagree (parallax), and blending more of them changes
// the answer, so more are chosen. The choice is in the report and the parts'
// settings; a bad value is a one-line error.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "apps/render_job.h"
#include "apps/views_choice.h"
#include "flight_fixture.h"
#include "io/text_file.h"
#include "mosaic/io/layout_json.h"
#include "mosaic/layout.h"
#include "mosaic/ray_mesh.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;
using namespace testing;

fs::path WriteLayout(const fs::path& dir, const std::string& radiance) {
  return WritePushbroomLayout(dir, radiance, "0004");
}

RenderJobResult Render(const fs::path& dir, const fs::path& layout) {
  RenderJob job;
  job.layout = layout;
  job.output = dir / "out.png";
  job.quiet = true;
  return RunRenderJob(job);
}

TEST(ViewsChoice, OneViewWhereTheViewsAgreeMoreWhereTheProxyMissesTheGround) {
  const fs::path dir = TempDir("views_auto");
  WriteFlight(dir, ZUp(), {-8, -4, 0, 4, 8});
  const RenderJobResult on_ground =
      Render(dir, WriteLayout(dir, R"({"proxy": "plane", "plane_z": 0, "views": "auto"})"));
  const nlohmann::json& chosen = on_ground.summary.at("proxy").at("views");
  EXPECT_EQ(chosen.at("chosen"), 1) << chosen.dump();
  EXPECT_EQ(on_ground.summary.at("views_per_ray"), 1);
  EXPECT_EQ(chosen.at("probe_rays"), 960);  // 4 per triangle of the 15 x 8 cells
  EXPECT_LE(chosen.at("rms_to_next").at(0).get<double>(), kViewsTolerance);
  EXPECT_NE(chosen.at("reason").get<std::string>().find("1 view per ray"), std::string::npos);

  const RenderJobResult above =
      Render(dir, WriteLayout(dir, R"({"proxy": "plane", "plane_z": 6, "views": "auto"})"));
  const nlohmann::json& more = above.summary.at("proxy").at("views");
  std::printf("on the ground: %s\n6 m above: %s\n", chosen.dump().c_str(), more.dump().c_str());
  EXPECT_GE(more.at("chosen").get<int>(), 2) << more.dump();
  EXPECT_EQ(above.summary.at("views_per_ray"), more.at("chosen"));
  // Every tested k but the chosen one changed the probes by more than the tolerance.
  const auto& rms = more.at("rms_to_next");
  for (int k = 1; k < more.at("chosen").get<int>(); ++k) {
    EXPECT_GT(rms.at(k - 1).get<double>(), kViewsTolerance) << more.dump();
  }
  // The chosen k renders what the layout naming it renders, and the report's ray
  // counts leave the probes out.
  const std::string auto_png = io::ReadTextFile(dir / "out.png");
  const RenderJobResult named =
      Render(dir, WriteLayout(dir, R"({"proxy": "plane", "plane_z": 6, "views": )" +
                                       more.at("chosen").dump() + "}"));
  EXPECT_EQ(io::ReadTextFile(dir / "out.png"), auto_png);
  for (const char* count : {"plane_fallback_rays", "infinity_rays", "unseen_rays"}) {
    EXPECT_EQ(named.summary.at("proxy").at(count), above.summary.at("proxy").at(count)) << count;
  }
  // A given number is kept, and no choice is reported.
  const RenderJobResult given =
      Render(dir, WriteLayout(dir, R"({"proxy": "plane", "plane_z": 6, "views": 3})"));
  EXPECT_EQ(given.summary.at("views_per_ray"), 3);
  EXPECT_FALSE(given.summary.at("proxy").contains("views"));
  fs::remove_all(dir);
}

TEST(ViewsChoice, TheLayoutReadsAndWritesAuto) {
  const fs::path dir = TempDir("views_auto_layout");
  WriteFlight(dir, ZUp(), {-8, 0, 8});
  const mosaic::Layout layout =
      mosaic::LoadLayout(WriteLayout(dir, R"({"proxy": "plane", "views": "auto"})"));
  EXPECT_TRUE(layout.radiance.views_auto);
  mosaic::SaveLayout(layout, dir / "again.json");
  EXPECT_TRUE(mosaic::LoadLayout(dir / "again.json").radiance.views_auto);
  ExpectError([&] { mosaic::LoadLayout(WriteLayout(dir, R"({"views": "many"})")); },
              "radiance.views: expected a number of views or \"auto\", got \"many\"");
  fs::remove_all(dir);
}

TEST(ViewsChoice, AMeshWithoutLookedUpTrianglesTakesOneView) {
  const fs::path dir = TempDir("views_auto_copy");
  const calib::Sequence sequence = calib::LoadSequence(WriteFlight(dir, ZUp(), {-8, 0, 8}));
  std::ofstream(dir / "copy.json") << R"({"version": 1, "sequence": "views.json",
    "output": {"width": 96, "height": 72}, "mesh": {"cell_px": 8},
    "fragments": [{"source": {"view": "0001"}}]})";
  const mosaic::Layout layout = mosaic::LoadLayout(dir / "copy.json");
  const mosaic::RayMesh mesh = mosaic::BuildMesh(layout, sequence);
  lightfield::LightField field(sequence, {});
  const ViewsChoice choice = ChooseViewsPerRay(mesh, /*use_copy_path=*/true, &field);
  EXPECT_EQ(choice.views, 1);
  EXPECT_EQ(choice.probe_rays, 0u);
  EXPECT_TRUE(choice.rms_to_next.empty());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::apps

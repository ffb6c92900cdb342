// Sampling planes (render --sampling-planes) fitted to the sequence's depth maps,
// estimated ones included, not to the proxy plane: a flight over flat ground whose
// views carry "estimated" depth maps (with confidence) that put the scene 10 m
// above the ground, rendered with the plane proxy.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "apps/render_job.h"
#include "calib/sequence.h"
#include "flight_fixture.h"
#include "io/image_io.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;
using namespace testing;

constexpr double kSceneHeight = 10;  // what the depth maps say (the images show z = 0)

// A pushbroom over the three views through the plane proxy z = 0.
fs::path WriteLayout(const fs::path& dir) {
  const fs::path file = dir / "layout.json";
  std::ofstream(file) << R"({"version": 1, "sequence": "views.json",
    "output": {"width": 120, "height": 60}, "mesh": {"cell_px": 8},
    "radiance": {"proxy": "plane", "plane_z": 0},
    "fragments": [{"source": {"pushbroom": {"from_view": "0000", "to_view": "0002",
                   "size": [120, 60]}}}]})";
  return file;
}

// Depth maps of the plane z = kSceneHeight (nadir views: z = altitude - height
// everywhere), unknown (0) where that plane's point has world x < `unknown_below_x`;
// confidence 1 where known. Rewrites views.json with them.
void AddEstimatedDepth(const fs::path& dir, double unknown_below_x) {
  calib::Sequence sequence = calib::LoadSequence(dir / "views.json");
  fs::create_directories(dir / "depth");
  for (calib::View& view : sequence.views) {
    const calib::Camera& camera = view.camera;
    const double z = kAltitude - kSceneHeight;
    cv::Mat depth(camera.height, camera.width, CV_32FC1), confidence;
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        const double world_x = camera.world_from_cam.translation().x() +
                               (x - camera.intrinsics.cx) / camera.intrinsics.fx * z;
        depth.at<float>(y, x) = world_x < unknown_below_x ? 0.0f : static_cast<float>(z);
      }
    }
    confidence = cv::Mat(depth.size(), CV_32FC1, cv::Scalar(1));
    confidence.setTo(0, depth <= 0);
    view.depth = dir / "depth" / (view.id + ".exr");
    view.confidence = dir / "depth" / (view.id + "_confidence.exr");
    io::WriteImage(*view.depth, depth, io::PixelType::kFloat);
    io::WriteImage(*view.confidence, confidence, io::PixelType::kFloat);
  }
  calib::SaveSequence(sequence, dir / "views.json");
}

nlohmann::json SamplingSummary(const fs::path& dir) {
  RenderJob job;
  job.layout = WriteLayout(dir);
  job.output = dir / "out.png";
  job.sampling_planes = true;
  job.quiet = true;
  return RunRenderJob(job).summary.at("sampling_planes");
}

// (scene depth - reference) of a fit: frame depths are affine in world height.
double Below(const nlohmann::json& s) {
  return s["median_vertex_depth"].get<double>() - s["reference_z"].get<double>();
}

TEST(SamplingDepth, FitsEstimatedDepthMapsNotTheProxyPlane) {
  const fs::path dir = TempDir("sampling_depth");
  WriteFlight(dir, ZUp(), {-8, 0, 8});
  const nlohmann::json plane = SamplingSummary(dir);
  EXPECT_NE(plane["depth_source"].get<std::string>().find("proxy plane"), std::string::npos);

  AddEstimatedDepth(dir, -1e9);  // every pixel known
  const nlohmann::json maps = SamplingSummary(dir);
  EXPECT_NE(maps["depth_source"].get<std::string>().find("estimated depth maps"),
            std::string::npos);
  // The scene the maps describe is 30 m below the cameras, the plane 40 m.
  EXPECT_NEAR(Below(maps) / Below(plane), (kAltitude - kSceneHeight) / kAltitude, 0.02);

  // Unknown pixels are left out, not answered by the plane (that would pull the
  // median towards 40 m for the part of the image with no estimate).
  AddEstimatedDepth(dir, 1.0);
  const nlohmann::json partial = SamplingSummary(dir);
  EXPECT_LT(partial["vertices_with_depth"].get<int>(),
            maps["vertices_with_depth"].get<int>() * 0.8);
  EXPECT_GT(partial["vertices_with_depth"].get<int>(), 0);
  EXPECT_NEAR(Below(partial) / Below(plane), (kAltitude - kSceneHeight) / kAltitude, 0.02);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::apps

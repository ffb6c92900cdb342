// Synthetic sequences (synth.h).
#include "scene/synth.h"

#include <string>
#include <system_error>

#include "base/error.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/progress.h"
#include "scene/render_view.h"

namespace rayspace::scene {
namespace {

void CheckSupersampling(int supersampling) {
  if (supersampling < 1 || supersampling > 16) {
    throw InputError("--supersampling: expected 1 to 16 samples per axis, got " +
                     std::to_string(supersampling));
  }
}

nlohmann::json BaseMetadata(const std::string& scene_name, uint64_t seed, int supersampling,
                            const Scene& scene) {
  const Eigen::AlignedBox3d bounds = scene.Bounds();
  nlohmann::json metadata;
  metadata["generator"] = "rayspace synth";
  metadata["scene"] = scene_name;
  metadata["seed"] = seed;
  metadata["supersampling"] = supersampling;
  metadata["triangles"] = scene.TriangleCount();
  metadata["scene_bounds"] = {{"min", {bounds.min().x(), bounds.min().y(), bounds.min().z()}},
                              {"max", {bounds.max().x(), bounds.max().y(), bounds.max().z()}}};
  return metadata;
}

}  // namespace

std::unique_ptr<Scene> LoadSceneByName(const std::string& name, uint64_t seed) {
  const std::filesystem::path path(name);
  if (path.extension() == ".obj" || path.extension() == ".OBJ") return LoadObjScene(path);
  return MakeBuiltinScene(name, seed);
}

calib::Sequence WriteSyntheticSequence(const RadianceSource& source,
                                       const std::vector<calib::Camera>& cameras,
                                       calib::Sequence sequence, const SynthOutputOptions& output) {
  CheckSupersampling(output.supersampling);
  io::CheckOutputDirectory(output.directory, io::ExistingOutput::kMustBeEmpty, output.force,
                           "--force");
  if (cameras.empty()) throw InputError("camera path: no cameras to render");
  for (size_t i = 0; i < cameras.size(); ++i) {
    calib::ValidateCamera(cameras[i], "camera path: camera " + std::to_string(i));
  }
  const std::filesystem::path directory = std::filesystem::absolute(output.directory);
  sequence.views = calib::ViewsForCameras(cameras, directory, /*with_depth=*/true);
  // Folders this run creates are removed again if it fails or is interrupted.
  io::OwnedDirectory owned_root(directory);
  io::OwnedDirectory owned_images(directory / "images");
  io::OwnedDirectory owned_depth(directory / "depth");

  io::Progress progress("synth", static_cast<int64_t>(cameras.size()), output.quiet);
  ViewRenderOptions render_options;
  render_options.supersampling = output.supersampling;
  for (const calib::View& view : sequence.views) {
    const ViewRender render = RenderView(source, view.camera, render_options);
    io::WriteImage(view.image, render.rgb, io::PixelType::kUint8);
    io::WriteImage(*view.depth, render.depth, io::PixelType::kFloat);
    progress.Advance();
  }
  // Last, so that an interrupted run leaves no loadable, incomplete sequence.
  calib::SaveSequence(sequence, directory / "views.json");
  owned_depth.Commit();
  owned_images.Commit();
  owned_root.Commit();
  return sequence;
}

calib::Sequence SynthesizeFlight(const FlightSynthOptions& options) {
  // Validate everything before the (slow) scene build and before any output.
  CheckSupersampling(options.output.supersampling);
  io::CheckOutputDirectory(options.output.directory, io::ExistingOutput::kMustBeEmpty,
                           options.output.force, "--force");
  const std::vector<calib::Camera> cameras = calib::GenerateFlightPath(options.path);
  const std::unique_ptr<Scene> scene = LoadSceneByName(options.scene, options.seed);
  calib::Sequence sequence;
  sequence.kind = calib::SequenceKind::kFlightPath;
  sequence.metadata =
      BaseMetadata(options.scene, options.seed, options.output.supersampling, *scene);
  return WriteSyntheticSequence(*scene, cameras, std::move(sequence), options.output);
}

calib::Sequence SynthesizeTurntable(const TurntableSynthOptions& options) {
  CheckSupersampling(options.output.supersampling);
  io::CheckOutputDirectory(options.output.directory, io::ExistingOutput::kMustBeEmpty,
                           options.output.force, "--force");
  const std::vector<calib::Camera> cameras = calib::GenerateTurntable(options.path);
  const std::unique_ptr<Scene> scene = LoadSceneByName(options.scene, options.seed);
  calib::Sequence sequence;
  sequence.kind = calib::SequenceKind::kTurntable;
  sequence.turntable = calib::Turntable{options.path.center, options.path.axis.normalized()};
  sequence.metadata =
      BaseMetadata(options.scene, options.seed, options.output.supersampling, *scene);
  return WriteSyntheticSequence(*scene, cameras, std::move(sequence), options.output);
}

}  // namespace rayspace::scene

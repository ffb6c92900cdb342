// Synthetic sequences (synth.h).
#include "scene/synth.h"

#include <functional>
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

namespace {

// What a flight and a turntable share: every check before the (slow) scene build
// and before any output, then the scene, its metadata in `sequence`, the images.
calib::Sequence Synthesize(const std::string& scene_name, uint64_t seed,
                           const SynthOutputOptions& output,
                           const std::function<std::vector<calib::Camera>()>& make_cameras,
                           calib::Sequence sequence) {
  CheckSupersampling(output.supersampling);
  io::CheckOutputDirectory(output.directory, io::ExistingOutput::kMustBeEmpty, output.force,
                           "--force");
  const std::vector<calib::Camera> cameras = make_cameras();
  const std::unique_ptr<Scene> scene = LoadSceneByName(scene_name, seed);
  sequence.metadata = BaseMetadata(scene_name, seed, output.supersampling, *scene);
  return WriteSyntheticSequence(*scene, cameras, std::move(sequence), output);
}

}  // namespace

calib::Sequence SynthesizeFlight(const FlightSynthOptions& options) {
  calib::Sequence sequence;
  sequence.kind = calib::SequenceKind::kFlightPath;
  return Synthesize(
      options.scene, options.seed, options.output,
      [&] { return calib::GenerateFlightPath(options.path); }, std::move(sequence));
}

calib::Sequence SynthesizeTurntable(const TurntableSynthOptions& options) {
  calib::Sequence sequence;
  sequence.kind = calib::SequenceKind::kTurntable;
  sequence.turntable = calib::Turntable{options.path.center, options.path.axis.normalized()};
  return Synthesize(
      options.scene, options.seed, options.output,
      [&] { return calib::GenerateTurntable(options.path); }, std::move(sequence));
}

}  // namespace rayspace::scene

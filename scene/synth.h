// Synthetic sequences: render a scene from generated camera paths and write what
// the rest of rayspace consumes:
//   DIR/images/NNNNNN.png  8-bit RGB colour (supersampled)
//   DIR/depth/NNNNNN.exr   32-bit float z-depth along the optical axis, 0 = miss
//   DIR/views.json        calib::SaveSequence format, cameras exact, metadata
//                         {generator: "rayspace synth", scene, seed, supersampling}
// Output directory policy: DIR must not exist or be empty, unless `force`; with
// `force` the files above are replaced, other files in DIR are left alone.
// All inputs are validated before anything is written; every file is written
// atomically and views.json last, so an interrupted run never leaves a loadable
// but incomplete sequence.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/camera.h"
#include "calib/path.h"
#include "calib/sequence.h"
#include "scene/radiance.h"
#include "scene/scene.h"

namespace rayspace::scene {

struct SynthOutputOptions {
  std::filesystem::path directory;
  int supersampling = 2;  // per axis, see ViewRenderOptions
  bool force = false;     // allow a non-empty directory
  bool quiet = false;     // no progress bar (also off when io::Progress is globally quiet)
};

// Renders every camera and writes the sequence (see the file comment). `sequence`
// supplies kind, turntable and metadata; its views are replaced by the rendered
// ones (ids "000000", "000001", ..., see calib::ViewsForCameras). Returns the sequence as written
// (absolute paths).
calib::Sequence WriteSyntheticSequence(const RadianceSource& source,
                                       const std::vector<calib::Camera>& cameras,
                                       calib::Sequence sequence, const SynthOutputOptions& output);

struct FlightSynthOptions {
  std::string scene = "city";  // built-in scene name or an .obj path
  uint64_t seed = 1;
  calib::FlightPathOptions path;
  SynthOutputOptions output;
};
calib::Sequence SynthesizeFlight(const FlightSynthOptions& options);

struct TurntableSynthOptions {
  std::string scene = "teapot";  // built-in scene name or an .obj path
  uint64_t seed = 1;
  calib::TurntableOptions path;
  SynthOutputOptions output;
};
calib::Sequence SynthesizeTurntable(const TurntableSynthOptions& options);

// A built-in scene by name, or an OBJ file if `name` ends in ".obj".
std::unique_ptr<Scene> LoadSceneByName(const std::string& name, uint64_t seed);

}  // namespace rayspace::scene

// The library calls the commands make, loaded when a command runs.
//
// The CLI is built as two files next to each other:
//   rayspace        the executable: main.cc, the command table and every command's
//                   options (cli/*_command.cc). It links CLI11 and header-only code
//                   only, so `rayspace --version`, `--help` and `rayspace CMD --help`
//                   start in milliseconds.
//   librayspace.so  every module (glc, io, calib, scene, mosaic, render, lightfield, depth, apps)
//   with OpenCV,
//                   OpenImageIO, Ceres, Embree and TBB — about 270 shared libraries
//                   whose dynamic linking costs about half a second of CPU time.
//                   Built from cli/library_calls.cc, which fills LibraryCalls.
//
// A command's callback reaches the library through Library():
//
//   app.callback([job] { Library().run_render_job(*job); });
//
// Library() loads librayspace.so on first use (with dlopen, from the executable's own
// folder), applies the -j/-q options there and returns its table. The executable must
// not call library functions directly: it would not link. A command that needs a new
// library function adds a member here and one line in cli/library_calls.cc; the
// member's type is decltype of the function, so the two cannot disagree.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "apps/animation.h"
#include "apps/demo.h"
#include "apps/depth_parts.h"
#include "apps/layout_generators.h"
#include "apps/render_job.h"
#include "apps/slurm_job.h"
#include "apps/trade.h"
#include "calib/checkerboard.h"
#include "calib/colmap.h"
#include "calib/nerf.h"
#include "calib/opencv_yaml.h"
#include "calib/path.h"
#include "calib/sequence.h"
#include "calib/show.h"
#include "depth/depth_job.h"
#include "glc/io/classify_json.h"
#include "glc/io/project_json.h"
#include "io/image_io.h"
#include "mosaic/io/layout_json.h"
#include "render/parts.h"
#include "scene/synth.h"

namespace rayspace::cli {

struct LibraryCalls {
  // -j/--threads (0 = all cores) for TBB, OpenCV and OpenImageIO, and -q/--quiet for
  // the progress bars; returns the thread count in effect.
  int (*configure)(int threads, bool quiet);

  // glc
  decltype(&glc::io::ClassifyFile) classify_file;
  decltype(&glc::io::ProjectFile) project_file;
  // io
  decltype(&io::PixelTypeFromName) pixel_type_from_name;
  // calib
  decltype(&calib::MakeFlightPathSequence) make_flight_path_sequence;
  decltype(&calib::MakeTurntableSequence) make_turntable_sequence;
  decltype(&calib::LoadSequence) load_sequence;
  decltype(&calib::SaveSequence) save_sequence;
  decltype(&calib::SummarizeSequence) summarize_sequence;
  decltype(&calib::WriteSequencePlot) write_sequence_plot;
  decltype(&calib::ImportColmap) import_colmap;
  decltype(&calib::ImportNerf) import_nerf;
  decltype(&calib::ImportOpenCv) import_opencv;
  decltype(&calib::ExpandImagePatterns) expand_image_patterns;
  decltype(&calib::CalibrateCheckerboard) calibrate_checkerboard;
  decltype(&calib::WriteCalibration) write_calibration;
  decltype(&calib::CalibrationReport) calibration_report;
  // scene
  decltype(&scene::SynthesizeFlight) synthesize_flight;
  decltype(&scene::SynthesizeTurntable) synthesize_turntable;
  // depth
  decltype(&depth::RunDepthJob) run_depth_job;
  // mosaic, render
  decltype(&mosaic::SaveLayout) save_layout;
  decltype(&render::ParsePart) parse_part;
  decltype(&render::MergeParts) merge_parts;
  // apps
  decltype(&apps::RunRenderJob) run_render_job;
  decltype(&apps::RunAnimation) run_animation;
  decltype(&apps::RunDemo) run_demo;
  decltype(&apps::RunDepthPart) run_depth_part;
  decltype(&apps::MergeDepthParts) merge_depth_parts;
  decltype(&apps::RunTrade) run_trade;
  decltype(&apps::ShortLabel) short_label;
  decltype(&apps::SubmitSlurm) submit_slurm;
  decltype(&apps::ParseTransition) parse_transition;
  decltype(&apps::MakePanoramaLayout) make_panorama_layout;
  decltype(&apps::MakeStripLayout) make_strip_layout;
  decltype(&apps::MakeOmniLayout) make_omni_layout;
  decltype(&apps::ParseNeocubistRegion) parse_neocubist_region;
  decltype(&apps::MakeNeocubistLayout) make_neocubist_layout;
};

// The name of the one symbol librayspace.so exports: a `const LibraryCalls`.
inline constexpr const char* kLibraryCallsSymbol = "rayspace_library_calls";

// Loads librayspace.so next to the executable on the first call (a failure to load
// is a runtime failure naming the file) and configures it with the command's
// -j/-q options (see AddCommonOptions).
const LibraryCalls& Library();

}  // namespace rayspace::cli

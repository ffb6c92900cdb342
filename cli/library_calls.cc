// The library side of cli/library.h: built into librayspace.so (not into the
// `rayspace` executable), whose only exported symbol is this table.
#include <OpenImageIO/imageio.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <opencv2/core.hpp>

#include <memory>

#include "cli/library.h"
#include "io/progress.h"

namespace rayspace::cli {
namespace {

int Configure(int threads, bool quiet) {
  static std::unique_ptr<tbb::global_control> thread_limit;  // lives as long as the process
  const int count = threads == 0 ? tbb::info::default_concurrency() : threads;
  thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                       static_cast<size_t>(count));
  cv::setNumThreads(count);
  OIIO::attribute("threads", count);
  io::Progress::SetGloballyQuiet(quiet);
  return count;
}

}  // namespace
}  // namespace rayspace::cli

extern "C" __attribute__((visibility("default")))
const rayspace::cli::LibraryCalls rayspace_library_calls = {
    .configure = &rayspace::cli::Configure,
    .classify_file = &rayspace::glc::io::ClassifyFile,
    .project_file = &rayspace::glc::io::ProjectFile,
    .pixel_type_from_name = &rayspace::io::PixelTypeFromName,
    .make_flight_path_sequence = &rayspace::calib::MakeFlightPathSequence,
    .make_turntable_sequence = &rayspace::calib::MakeTurntableSequence,
    .load_sequence = &rayspace::calib::LoadSequence,
    .save_sequence = &rayspace::calib::SaveSequence,
    .summarize_sequence = &rayspace::calib::SummarizeSequence,
    .write_sequence_plot = &rayspace::calib::WriteSequencePlot,
    .import_colmap = &rayspace::calib::ImportColmap,
    .import_nerf = &rayspace::calib::ImportNerf,
    .import_opencv = &rayspace::calib::ImportOpenCv,
    .expand_image_patterns = &rayspace::calib::ExpandImagePatterns,
    .calibrate_checkerboard = &rayspace::calib::CalibrateCheckerboard,
    .write_calibration = &rayspace::calib::WriteCalibration,
    .calibration_report = &rayspace::calib::CalibrationReport,
    .synthesize_flight = &rayspace::scene::SynthesizeFlight,
    .synthesize_turntable = &rayspace::scene::SynthesizeTurntable,
    .run_depth_job = &rayspace::depth::RunDepthJob,
    .save_layout = &rayspace::mosaic::SaveLayout,
    .parse_part = &rayspace::render::ParsePart,
    .merge_parts = &rayspace::render::MergeParts,
    .run_render_job = &rayspace::apps::RunRenderJob,
    .run_animation = &rayspace::apps::RunAnimation,
    .run_demo = &rayspace::apps::RunDemo,
    .run_depth_part = &rayspace::apps::RunDepthPart,
    .merge_depth_parts = &rayspace::apps::MergeDepthParts,
    .run_trade = &rayspace::apps::RunTrade,
    .short_label = &rayspace::apps::ShortLabel,
    .submit_slurm = &rayspace::apps::SubmitSlurm,
    .parse_transition = &rayspace::apps::ParseTransition,
    .make_panorama_layout = &rayspace::apps::MakePanoramaLayout,
    .make_strip_layout = &rayspace::apps::MakeStripLayout,
    .make_omni_layout = &rayspace::apps::MakeOmniLayout,
    .parse_neocubist_region = &rayspace::apps::ParseNeocubistRegion,
    .make_neocubist_layout = &rayspace::apps::MakeNeocubistLayout,
};

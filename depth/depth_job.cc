#include "depth/depth_job.h"

#include <unistd.h>

#include <cctype>
#include <set>
#include <system_error>

#include "base/error.h"
#include "io/atomic_file.h"
#include "io/image_io.h"
#include "io/json_io.h"

namespace rayspace::depth {
namespace {

namespace fs = std::filesystem;

std::string FileStem(const std::string& id) {
  std::string stem = fs::path(id).stem().string();
  if (stem.empty() || stem == "." || stem == "..") stem = id;
  for (char& c : stem) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) c = '_';
  }
  return stem;
}

}  // namespace

std::vector<std::string> DepthFileStems(const calib::Sequence& sequence) {
  std::set<std::string> used;
  std::vector<std::string> stems;
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    std::string stem = FileStem(sequence.views[i].id);
    if (!used.insert(stem).second) {
      stem += "_" + std::to_string(i);
      used.insert(stem);
    }
    stems.push_back(stem);
  }
  return stems;
}

fs::path DepthMapPath(const fs::path& dir, const std::string& stem) {
  return dir / "depth" / (stem + ".exr");
}

fs::path ConfidenceMapPath(const fs::path& dir, const std::string& stem) {
  return dir / "confidence" / (stem + ".exr");
}

nlohmann::json DepthSettings(const DepthOptions& options) {
  nlohmann::json settings = {{"generator", "rayspace depth"}, {"neighbours", options.neighbours},
                             {"window", options.window},      {"hypotheses", options.hypotheses},
                             {"scale", options.scale},        {"consistency", options.consistency},
                             {"smoothing", options.smoothing}};
  if (options.depth_range) {
    settings["depth_range"] = {options.depth_range->first, options.depth_range->second};
  }
  return settings;
}

void WriteViewMaps(const ViewDepth& view, const fs::path& depth_file,
                   const fs::path& confidence_file) {
  io::WriteImage(depth_file, view.depth, io::PixelType::kFloat);
  io::WriteImage(confidence_file, view.confidence, io::PixelType::kFloat);
}

DepthJobResult RunDepthJob(const DepthJob& job) {
  CheckDepthOptions(job.options);
  if (job.output.empty()) throw InputError("-o: an output directory is required");
  fs::path dir = fs::absolute(job.output).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  io::CheckOutputDirectory(dir, io::ExistingOutput::kMustBeEmpty);
  calib::Sequence sequence = calib::LoadSequence(job.sequence);
  const DepthEstimate estimate = EstimateDepth(sequence, job.options, job.sequence.string());

  const fs::path staging = dir.parent_path() / ("." + dir.filename().string() + ".partial-" +
                                                std::to_string(::getpid()));
  {
    std::error_code ignored;
    fs::remove_all(staging, ignored);
  }
  // Removed with everything in it on failure or interrupt; kept once renamed into place.
  io::OwnedDirectory staging_folder(staging);
  const std::vector<std::string> stems = DepthFileStems(sequence);
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    calib::View& view = sequence.views[i];
    view.depth = DepthMapPath(staging, stems[i]);
    view.confidence = ConfidenceMapPath(staging, stems[i]);
    WriteViewMaps(estimate.views[i], *view.depth, *view.confidence);
  }
  sequence.metadata["depth"] = DepthSettings(job.options);
  calib::SaveSequence(sequence, staging / "views.json");
  DepthJobResult result;
  result.report = estimate.Report(sequence);
  io::WriteJsonFileAtomic(staging / "report.json", result.report);

  // Into place: one rename (an empty DIR is replaced).
  std::error_code error;
  if (fs::exists(dir, error)) fs::remove(dir, error);
  fs::rename(staging, dir, error);
  if (error) {
    throw InputError("-o " + dir.string() + ": cannot move the results into place (" +
                     error.message() + ")");
  }
  staging_folder.Commit();
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    sequence.views[i].depth = DepthMapPath(dir, stems[i]);
    sequence.views[i].confidence = ConfidenceMapPath(dir, stems[i]);
  }
  result.sequence = std::move(sequence);
  return result;
}

}  // namespace rayspace::depth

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

void CheckOutput(const fs::path& dir) {
  std::error_code error;
  const fs::file_status status = fs::status(dir, error);
  if (!fs::exists(status)) return;
  if (!fs::is_directory(status)) {
    throw InputError("-o " + dir.string() + ": exists and is not a directory");
  }
  if (!fs::is_empty(dir, error)) {
    throw InputError("-o " + dir.string() + ": directory is not empty (nothing is overwritten)");
  }
}

std::string FileStem(const std::string& id) {
  std::string stem = fs::path(id).stem().string();
  if (stem.empty() || stem == "." || stem == "..") stem = id;
  for (char& c : stem) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) c = '_';
  }
  return stem;
}

}  // namespace

DepthJobResult RunDepthJob(const DepthJob& job) {
  CheckDepthOptions(job.options);
  if (job.output.empty()) throw InputError("-o: an output directory is required");
  fs::path dir = fs::absolute(job.output).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  CheckOutput(dir);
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
  std::set<std::string> used;
  std::vector<std::string> stems;
  for (size_t i = 0; i < sequence.views.size(); ++i) {
    std::string stem = FileStem(sequence.views[i].id);
    if (!used.insert(stem).second) {
      stem += "_" + std::to_string(i);
      used.insert(stem);
    }
    stems.push_back(stem);
    calib::View& view = sequence.views[i];
    view.depth = staging / "depth" / (stem + ".exr");
    view.confidence = staging / "confidence" / (stem + ".exr");
    io::WriteImage(*view.depth, estimate.views[i].depth, io::PixelType::kFloat);
    io::WriteImage(*view.confidence, estimate.views[i].confidence, io::PixelType::kFloat);
  }
  sequence.metadata["depth"] = {
      {"generator", "rayspace depth"}, {"neighbours", job.options.neighbours},
      {"window", job.options.window},  {"hypotheses", job.options.hypotheses},
      {"scale", job.options.scale},    {"consistency", job.options.consistency}};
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
    sequence.views[i].depth = dir / "depth" / (stems[i] + ".exr");
    sequence.views[i].confidence = dir / "confidence" / (stems[i] + ".exr");
  }
  result.sequence = std::move(sequence);
  return result;
}

}  // namespace rayspace::depth

#include "apps/depth_parts.h"

#include <map>
#include <string_view>
#include <system_error>

#include "apps/part_records.h"
#include "base/error.h"
#include "calib/sequence.h"
#include "io/atomic_file.h"
#include "io/json_io.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kKind = "depth";
constexpr std::string_view kInputs = "sequence file";

void RefuseMerged(const fs::path& dir) {
  std::error_code error;
  if (fs::exists(dir / "views.json", error)) {
    throw InputError("-o " + dir.string() +
                     ": views.json exists (the depth run there is complete; nothing is "
                     "overwritten)");
  }
}

}  // namespace

DepthPartResult RunDepthPart(const depth::DepthJob& job, const render::Part& part) {
  depth::CheckDepthOptions(job.options);
  const fs::path dir = PartsOutputDir(job.output);
  std::error_code error;
  if (fs::exists(dir, error) && !fs::is_directory(dir, error)) {
    throw InputError("-o " + dir.string() + ": exists and is not a directory");
  }
  RefuseMerged(dir);
  const calib::Sequence sequence = calib::LoadSequence(job.sequence);
  const int total = static_cast<int>(sequence.views.size());
  if (part.count > total) {
    throw InputError("--part " + render::ToString(part) + ": more parts than the " +
                     std::to_string(total) + " views of " + job.sequence.string());
  }
  const std::string source = render::HashFiles({job.sequence});
  const nlohmann::json settings = depth::DepthSettings(job.options);
  for (const PartRecord& record : ReadPartRecords(dir, kKind)) {
    CheckSameRun(record, kKind, kInputs, source, settings, part.count);
  }
  const render::Range views = render::PartRange(part, total);
  const depth::DepthEstimate estimate = depth::EstimateDepth(
      sequence, job.options, job.sequence.string(), depth::ViewRange{views.begin, views.end});
  const std::vector<std::string> stems = depth::DepthFileStems(sequence);
  for (int i = views.begin; i < views.end; ++i) {
    io::WriteFileAtomic(depth::DepthMapPath(dir, stems[i]), [&](const fs::path& temporary) {
      io::WriteImage(temporary, estimate.views[i].depth, io::PixelType::kFloat);
    });
    io::WriteFileAtomic(depth::ConfidenceMapPath(dir, stems[i]), [&](const fs::path& temporary) {
      io::WriteImage(temporary, estimate.views[i].confidence, io::PixelType::kFloat);
    });
  }
  const nlohmann::json all = estimate.Report(sequence)["views"];
  nlohmann::json entries = nlohmann::json::array();
  for (int i = views.begin; i < views.end; ++i) entries.push_back(all[i]);
  DepthPartResult result;
  result.views = views;
  result.report = {{"part", render::ToString(part)},
                   {"source", source},
                   {"settings", settings},
                   {"views", {views.begin, views.end}},
                   {"report", entries}};
  io::WriteJsonFileAtomic(PartRecordPath(dir, kKind, part), result.report);
  return result;
}

depth::DepthJobResult MergeDepthParts(const depth::DepthJob& job) {
  depth::CheckDepthOptions(job.options);
  const fs::path dir = PartsOutputDir(job.output);
  std::error_code error;
  if (!fs::is_directory(dir, error)) {
    throw InputError("-o " + dir.string() + ": no such directory (run the parts first)");
  }
  RefuseMerged(dir);
  calib::Sequence sequence = calib::LoadSequence(job.sequence);
  const int total = static_cast<int>(sequence.views.size());
  const std::vector<PartRecord> records = ReadPartRecords(dir, kKind);
  const std::string source = render::HashFiles({job.sequence});
  const nlohmann::json settings = depth::DepthSettings(job.options);
  for (const PartRecord& record : records) {
    CheckSameRun(record, kKind, kInputs, source, settings, records.front().part.count);
  }
  const std::map<int, const PartRecord*> by_index =
      EveryPart(records, dir, "run rayspace depth ... --part K/N first");
  const std::vector<std::string> stems = depth::DepthFileStems(sequence);
  nlohmann::json views_json = nlohmann::json::array();
  for (const auto& [k, record] : by_index) {
    const render::Range range = render::PartRange(record->part, total);
    const nlohmann::json& entries = record->json["report"];
    if (!entries.is_array() || static_cast<int>(entries.size()) != range.end - range.begin) {
      throw InputError(record->file.string() + ": report: expected " +
                       std::to_string(range.end - range.begin) + " view entries");
    }
    for (int i = range.begin; i < range.end; ++i) {
      const nlohmann::json& entry = entries[i - range.begin];
      if (!entry.is_object() || entry.value("id", std::string()) != sequence.views[i].id) {
        throw InputError(record->file.string() + ": report[" + std::to_string(i - range.begin) +
                         "]: expected view id \"" + sequence.views[i].id + "\"");
      }
      views_json.push_back(entry);
    }
  }
  for (int i = 0; i < total; ++i) {
    calib::View& view = sequence.views[i];
    view.depth = depth::DepthMapPath(dir, stems[i]);
    view.confidence = depth::ConfidenceMapPath(dir, stems[i]);
    for (const fs::path& file : {*view.depth, *view.confidence}) {
      if (!fs::is_regular_file(file, error)) {
        throw InputError(file.string() +
                         ": missing (its part's record is there but the map is "
                         "not: rerun that part)");
      }
    }
  }
  sequence.metadata["depth"] = settings;
  depth::DepthJobResult result;
  result.report = {{"views", views_json}};
  // As the single run writes them; views.json last (it marks DIR complete).
  io::WriteJsonFileAtomic(dir / "report.json", result.report);
  calib::SaveSequence(sequence, dir / "views.json");
  fs::remove_all(dir / "parts", error);
  result.sequence = std::move(sequence);
  return result;
}

}  // namespace rayspace::apps

#include "apps/depth_parts.h"

#include <algorithm>
#include <map>
#include <regex>
#include <system_error>

#include "base/error.h"
#include "calib/sequence.h"
#include "io/atomic_file.h"
#include "io/json_io.h"

namespace rayspace::apps {
namespace {

namespace fs = std::filesystem;

fs::path OutputDir(const depth::DepthJob& job) {
  if (job.output.empty()) throw InputError("-o: an output directory is required");
  fs::path dir = fs::absolute(job.output).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  return dir;
}

fs::path RecordPath(const fs::path& dir, const render::Part& part) {
  return dir / "parts" /
         ("depth-" + std::to_string(part.index) + "-of-" + std::to_string(part.count) + ".json");
}

struct Record {
  fs::path file;
  render::Part part;
  nlohmann::json json;
};

// The part records in DIR/parts (none if the folder does not exist).
std::vector<Record> ReadRecords(const fs::path& dir) {
  std::vector<Record> records;
  const fs::path folder = dir / "parts";
  std::error_code error;
  if (!fs::is_directory(folder, error)) return records;
  static const std::regex name(R"(depth-([0-9]+)-of-([0-9]+)\.json)");
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder, error)) {
    std::smatch match;
    const std::string file = entry.path().filename().string();
    if (std::regex_match(file, match, name)) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    Record record;
    record.file = file;
    record.json = io::ReadJsonFile(file);
    const std::string where = file.string();
    if (!record.json.is_object() || !record.json.contains("part") ||
        !record.json["part"].is_string()) {
      throw InputError(where + ": part: expected \"K/N\" (not a depth part record)");
    }
    record.part = render::ParsePart(record.json["part"].get<std::string>(), where + ": part");
    records.push_back(std::move(record));
  }
  return records;
}

// A record of another run (sequence file, settings or part count) than this one.
void CheckSameRun(const Record& record, const std::string& source, const nlohmann::json& settings,
                  int count) {
  const std::string where = record.file.string();
  if (record.json.value("source", std::string()) != source) {
    throw InputError(where + ": source: a part of another sequence file (SHA-1 " +
                     record.json.value("source", std::string("missing")) + ", this one " + source +
                     ")");
  }
  if (record.json.value("settings", nlohmann::json()) != settings) {
    throw InputError(where + ": settings: a part made with other depth settings (" +
                     record.json.value("settings", nlohmann::json()).dump() + ", these " +
                     settings.dump() + ")");
  }
  if (record.part.count != count) {
    throw InputError(where + ": part: a part of " + std::to_string(record.part.count) +
                     " parts, this run has " + std::to_string(count));
  }
}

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
  const fs::path dir = OutputDir(job);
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
  for (const Record& record : ReadRecords(dir)) {
    CheckSameRun(record, source, settings, part.count);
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
  io::WriteJsonFileAtomic(RecordPath(dir, part), result.report);
  return result;
}

depth::DepthJobResult MergeDepthParts(const depth::DepthJob& job) {
  depth::CheckDepthOptions(job.options);
  const fs::path dir = OutputDir(job);
  std::error_code error;
  if (!fs::is_directory(dir, error)) {
    throw InputError("-o " + dir.string() + ": no such directory (run the parts first)");
  }
  RefuseMerged(dir);
  calib::Sequence sequence = calib::LoadSequence(job.sequence);
  const int total = static_cast<int>(sequence.views.size());
  const std::vector<Record> records = ReadRecords(dir);
  if (records.empty()) {
    throw InputError("-o " + dir.string() + ": no part records in " + (dir / "parts").string() +
                     " (run rayspace depth ... --part K/N first)");
  }
  const std::string source = render::HashFiles({job.sequence});
  const nlohmann::json settings = depth::DepthSettings(job.options);
  const int count = records.front().part.count;
  std::map<int, const Record*> by_index;
  for (const Record& record : records) {
    CheckSameRun(record, source, settings, count);
    by_index[record.part.index] = &record;
  }
  std::vector<std::string> missing;
  for (int k = 1; k <= count; ++k) {
    if (!by_index.count(k)) missing.push_back(std::to_string(k) + "/" + std::to_string(count));
  }
  if (!missing.empty()) {
    std::string list;
    for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
    throw InputError("-o " + dir.string() + ": merge: part " + list + " missing (no " +
                     (dir / "parts").string() + " record: the part has not finished)");
  }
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

#include "apps/part_records.h"

#include <algorithm>
#include <regex>
#include <string>
#include <system_error>

#include "base/error.h"
#include "io/json_io.h"

namespace rayspace::apps {

namespace fs = std::filesystem;

fs::path PartsOutputDir(const fs::path& given) {
  if (given.empty()) throw InputError("-o: an output directory is required");
  fs::path dir = fs::absolute(given).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  return dir;
}

fs::path PartRecordPath(const fs::path& dir, std::string_view kind, const render::Part& part) {
  return dir / "parts" /
         (std::string(kind) + "-" + std::to_string(part.index) + "-of-" +
          std::to_string(part.count) + ".json");
}

std::vector<PartRecord> ReadPartRecords(const fs::path& dir, std::string_view kind) {
  std::vector<PartRecord> records;
  const fs::path folder = dir / "parts";
  std::error_code error;
  if (!fs::is_directory(folder, error)) return records;
  const std::regex name(std::string(kind) + R"(-([0-9]+)-of-([0-9]+)\.json)");
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder, error)) {
    if (std::regex_match(entry.path().filename().string(), name)) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    PartRecord record;
    record.file = file;
    record.json = io::ReadJsonFile(file);
    const std::string where = file.string();
    if (!record.json.is_object() || !record.json.contains("part") ||
        !record.json["part"].is_string()) {
      throw InputError(where + ": part: expected \"K/N\" (not a " + std::string(kind) +
                       " part record)");
    }
    record.part = render::ParsePart(record.json["part"].get<std::string>(), where + ": part");
    records.push_back(std::move(record));
  }
  return records;
}

void CheckSameRun(const PartRecord& record, std::string_view kind, std::string_view inputs,
                  std::string_view source, const nlohmann::json& settings, int count) {
  const std::string where = record.file.string();
  const std::string recorded = record.json.value("source", std::string("missing"));
  if (recorded != source) {
    throw InputError(where + ": source: a part of another " + std::string(inputs) + " (SHA-1 " +
                     recorded + ", this one " + std::string(source) + ")");
  }
  if (record.json.value("settings", nlohmann::json()) != settings) {
    throw InputError(where + ": settings: a part made with other " + std::string(kind) +
                     " settings (" + record.json.value("settings", nlohmann::json()).dump() +
                     ", these " + settings.dump() + ")");
  }
  if (record.part.count != count) {
    throw InputError(where + ": part: a part of " + std::to_string(record.part.count) +
                     " parts, this run has " + std::to_string(count));
  }
}

std::map<int, const PartRecord*> EveryPart(const std::vector<PartRecord>& records,
                                           const fs::path& dir, std::string_view how) {
  if (records.empty()) {
    throw InputError("-o " + dir.string() + ": no part records in " + (dir / "parts").string() +
                     " (" + std::string(how) + ")");
  }
  const int count = records.front().part.count;
  std::map<int, const PartRecord*> by_index;
  for (const PartRecord& record : records) by_index[record.part.index] = &record;
  std::string missing;
  for (int k = 1; k <= count; ++k) {
    if (by_index.count(k) == 0) {
      missing += (missing.empty() ? "" : ", ") + std::to_string(k) + "/" + std::to_string(count);
    }
  }
  if (!missing.empty()) {
    throw InputError("-o " + dir.string() + ": merge: part " + missing + " missing (no " +
                     (dir / "parts").string() + " record: the part has not finished)");
  }
  return by_index;
}

}  // namespace rayspace::apps

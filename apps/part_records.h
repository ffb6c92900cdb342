// The records that the parts of one job spread over several machines leave in
// their shared output folder (`rayspace depth --part`, `rayspace animate
// --part`): DIR/parts/<kind>-K-of-N.json, written by part K when its files are
// in place, read by the merge, which removes DIR/parts once the whole result is
// there. A record is a JSON object with at least
//   "part":     "K/N"
//   "source":   a hash of the job's inputs (render::HashFiles)
//   "settings": the knobs that change the output
// and whatever else the job needs at the merge.
#pragma once

#include <filesystem>
#include <map>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "render/parts.h"

namespace rayspace::apps {

struct PartRecord {
  std::filesystem::path file;
  render::Part part;
  nlohmann::json json;
};

// `dir` as given to -o, absolute and without a trailing separator. Throws
// InputError if it is empty.
std::filesystem::path PartsOutputDir(const std::filesystem::path& given);

// DIR/parts/<kind>-K-of-N.json.
std::filesystem::path PartRecordPath(const std::filesystem::path& dir, std::string_view kind,
                                     const render::Part& part);

// The records of `kind` in DIR/parts, by file name (none if there is no such
// folder). Throws InputError naming a record that is not JSON or has no "part".
std::vector<PartRecord> ReadPartRecords(const std::filesystem::path& dir, std::string_view kind);

// Throws InputError naming the record if it belongs to another run: another
// source (`inputs` says what the hash covers, e.g. "sequence file"), other
// settings (`kind` names them), or another part count.
void CheckSameRun(const PartRecord& record, std::string_view kind, std::string_view inputs,
                  std::string_view source, const nlohmann::json& settings, int count);

// The records by part index, once every part 1..N of `records` (all of one run,
// N from the first) is there. Throws InputError "-o DIR: merge: part 2/3 missing
// ..." otherwise, or if there are no records at all (`how` says how to make
// them).
std::map<int, const PartRecord*> EveryPart(const std::vector<PartRecord>& records,
                                           const std::filesystem::path& dir, std::string_view how);

}  // namespace rayspace::apps

// JSON files with errors that name the file and the field.
//
// Field accessors take a `where` string such as "views.json: views[3].intrinsics"
// and throw InputError("views.json: views[3].intrinsics.fx: expected a finite
// number, got \"abc\"") so that a user knows exactly what to fix.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace rayspace::io {

// Parses `path` ("-" reads stdin). Throws InputError with the byte position of a
// syntax error.
// Files larger than limits::kMaxTextFileBytes or nested deeper than
// limits::kMaxNestingDepth are InputErrors, checked before parsing.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);
// The same for text already in memory; `name` starts every error message.
nlohmann::json ParseJsonText(std::string_view text, std::string_view name);
// Throws InputError if `text` nests arrays/objects deeper than
// limits::kMaxNestingDepth (a linear scan that knows JSON strings; run before a
// parser that recurses).
void CheckJsonNesting(std::string_view text, std::string_view name);

// Writes `value` (indented by 2) atomically.
void WriteJsonFileAtomic(const std::filesystem::path& path, const nlohmann::json& value);

// "<where>.<key>" or "<where>[index]".
std::string FieldName(std::string_view where, std::string_view key);
std::string IndexName(std::string_view where, size_t index);

// The member `key` of `object`; throws if `object` is not an object or lacks it.
const nlohmann::json& RequireField(const nlohmann::json& object, std::string_view key,
                                   std::string_view where);
// The member or nullptr (still throws if `object` is not an object).
const nlohmann::json* OptionalField(const nlohmann::json& object, std::string_view key,
                                    std::string_view where);

double RequireFiniteNumber(const nlohmann::json& value, std::string_view where);
// A finite number in [lo, hi] (e.g. a colour component in [0, 1]).
double RequireNumberInRange(const nlohmann::json& value, std::string_view where, double lo,
                            double hi);
// Integers are range-checked, never truncated: a value outside [lo, hi] (or, for
// the int form, outside int) is an InputError "<where>: must be in LO..HI, got V".
int RequireInt(const nlohmann::json& value, std::string_view where);
int64_t RequireInt(const nlohmann::json& value, std::string_view where, int64_t lo, int64_t hi);
std::string RequireString(const nlohmann::json& value, std::string_view where);
const nlohmann::json& RequireArray(const nlohmann::json& value, std::string_view where,
                                   std::optional<size_t> size = std::nullopt);

}  // namespace rayspace::io

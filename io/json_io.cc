#include "io/json_io.h"

#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <sstream>

#include "base/error.h"
#include "base/limits.h"
#include "io/atomic_file.h"
#include "io/text_file.h"

namespace rayspace::io {
namespace {

// A short description of `value` for an error message. Containers are never
// dumped (a deep or huge value would make dump() recurse or the line unreadable).
std::string Shown(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::object:
      return "an object";
    case nlohmann::json::value_t::array:
      return "an array of " + std::to_string(value.size()) + " entries";
    case nlohmann::json::value_t::string: {
      const std::string& text = value.get_ref<const std::string&>();
      if (text.size() <= 40) return nlohmann::json(text).dump();
      return nlohmann::json(text.substr(0, 37)).dump() + "...";
    }
    default:
      return value.dump();  // number, boolean, null: a few characters
  }
}

}  // namespace

void CheckJsonNesting(std::string_view text, std::string_view name) {
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > limits::kMaxNestingDepth) {
        throw InputError(std::string(name) + ": nested deeper than " +
                         std::to_string(limits::kMaxNestingDepth) + " levels at byte " +
                         std::to_string(i + 1));
      }
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

nlohmann::json ParseJsonText(std::string_view text, std::string_view name) {
  CheckJsonNesting(text, name);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& error) {
    throw InputError(std::string(name) + ": invalid JSON at byte " + std::to_string(error.byte));
  } catch (const nlohmann::json::exception& error) {  // e.g. out_of_range for 1e999
    throw InputError(std::string(name) + ": invalid JSON: " + error.what() +
                     " (numbers must be finite doubles)");
  }
}

nlohmann::json ReadJsonFile(const std::filesystem::path& path) {
  if (path == "-") return ParseJsonText(ReadTextStream(std::cin, "<stdin>"), "<stdin>");
  return ParseJsonText(ReadTextFile(path), path.string());
}

void WriteJsonFileAtomic(const std::filesystem::path& path, const nlohmann::json& value) {
  WriteTextFileAtomic(path, value.dump(2) + "\n");
}

std::string FieldName(std::string_view where, std::string_view key) {
  std::string name(where);
  if (!name.empty() && name.back() != ' ') name += '.';
  return name + std::string(key);
}

std::string IndexName(std::string_view where, size_t index) {
  return std::string(where) + "[" + std::to_string(index) + "]";
}

const nlohmann::json* OptionalField(const nlohmann::json& object, std::string_view key,
                                    std::string_view where) {
  if (!object.is_object()) {
    throw InputError(std::string(where) + ": expected an object, got " + Shown(object));
  }
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

const nlohmann::json& RequireField(const nlohmann::json& object, std::string_view key,
                                   std::string_view where) {
  const nlohmann::json* field = OptionalField(object, key, where);
  if (field == nullptr) throw InputError(FieldName(where, key) + ": missing");
  return *field;
}

double RequireFiniteNumber(const nlohmann::json& value, std::string_view where) {
  if (!value.is_number()) {
    throw InputError(std::string(where) + ": expected a finite number, got " + Shown(value));
  }
  const double number = value.get<double>();
  if (!std::isfinite(number)) {
    throw InputError(std::string(where) + ": expected a finite number, got " + Shown(value));
  }
  return number;
}

double RequireNumberInRange(const nlohmann::json& value, std::string_view where, double lo,
                            double hi) {
  const double number = RequireFiniteNumber(value, where);
  if (!(number >= lo && number <= hi)) {
    std::ostringstream text;
    text << where << ": must be in [" << lo << ", " << hi << "], got " << Shown(value);
    throw InputError(text.str());
  }
  return number;
}

int64_t RequireInt(const nlohmann::json& value, std::string_view where, int64_t lo, int64_t hi) {
  if (!value.is_number_integer()) {
    throw InputError(std::string(where) + ": expected an integer, got " + Shown(value));
  }
  // Unsigned values above INT64_MAX are out of every range rayspace reads.
  if (value.is_number_unsigned() &&
      value.get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
    throw InputError(std::string(where) + ": must be in " + std::to_string(lo) + ".." +
                     std::to_string(hi) + ", got " + Shown(value));
  }
  const int64_t number = value.get<int64_t>();
  limits::CheckRange(number, lo, hi, where);
  return number;
}

int RequireInt(const nlohmann::json& value, std::string_view where) {
  return static_cast<int>(
      RequireInt(value, where, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
}

std::string RequireString(const nlohmann::json& value, std::string_view where) {
  if (!value.is_string()) {
    throw InputError(std::string(where) + ": expected a string, got " + Shown(value));
  }
  return value.get<std::string>();
}

const nlohmann::json& RequireArray(const nlohmann::json& value, std::string_view where,
                                   std::optional<size_t> size) {
  if (!value.is_array()) {
    throw InputError(std::string(where) + ": expected an array, got " + Shown(value));
  }
  if (size && value.size() != *size) {
    throw InputError(std::string(where) + ": expected " + std::to_string(*size) + " entries, got " +
                     std::to_string(value.size()));
  }
  return value;
}

}  // namespace rayspace::io

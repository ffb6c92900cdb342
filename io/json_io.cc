#include "io/json_io.h"

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "base/error.h"
#include "io/atomic_file.h"

namespace rayspace::io {
namespace {

std::string Shown(const nlohmann::json& value) {
  std::string text = value.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return text;
}

}  // namespace

nlohmann::json ReadJsonFile(const std::filesystem::path& path) {
  std::string text;
  if (path == "-") {
    std::ostringstream buffer;
    buffer << std::cin.rdbuf();
    text = buffer.str();
  } else {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path.string() + ": cannot open file");
    std::ostringstream buffer;
    buffer << in.rdbuf();
    text = buffer.str();
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& error) {
    throw InputError((path == "-" ? std::string("<stdin>") : path.string()) +
                     ": invalid JSON at byte " + std::to_string(error.byte));
  } catch (const nlohmann::json::exception& error) {  // e.g. out_of_range for 1e999
    throw InputError((path == "-" ? std::string("<stdin>") : path.string()) +
                     ": invalid JSON: " + error.what() + " (numbers must be finite doubles)");
  }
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

int RequireInt(const nlohmann::json& value, std::string_view where) {
  if (!value.is_number_integer()) {
    throw InputError(std::string(where) + ": expected an integer, got " + Shown(value));
  }
  return value.get<int>();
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
    throw InputError(std::string(where) + ": expected " + std::to_string(*size) +
                     " entries, got " + std::to_string(value.size()));
  }
  return value;
}

}  // namespace rayspace::io

#include "io/text_file.h"

#include <cstdint>
#include <fstream>

#include "base/error.h"
#include "base/limits.h"

namespace rayspace::io {

std::string ReadTextStream(std::istream& in, std::string_view name) {
  std::string text;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof(buffer)) || in.gcount() > 0) {
    text.append(buffer, static_cast<size_t>(in.gcount()));
    if (static_cast<int64_t>(text.size()) > limits::kMaxTextFileBytes) {
      throw InputError(std::string(name) + ": larger than " +
                       std::to_string(limits::kMaxTextFileBytes) + " bytes");
    }
  }
  if (in.bad()) throw InputError(std::string(name) + ": cannot read file");
  return text;
}

std::string ReadTextFile(const std::filesystem::path& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    throw InputError(path.string() + ": is a directory, expected a file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open file");
  return ReadTextStream(in, path.string());
}

}  // namespace rayspace::io

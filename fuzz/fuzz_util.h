// Shared by the libFuzzer harnesses: a per-process scratch folder for parsers
// that read files, and the rule that only InputError is an expected outcome.
//
// Every harness feeds its bytes to one parser. A parser may reject the input
// (rayspace::InputError); anything else that escapes (another exception, a
// sanitizer report, a crash, a hang) is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "base/error.h"

namespace rayspace::fuzz {

inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path d =
        std::filesystem::temp_directory_path() / ("rayspace-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::filesystem::path WriteScratch(const std::string& name, std::string_view bytes) {
  const std::filesystem::path path = ScratchDir() / name;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

// Splits `bytes` at the first "\n====\n" (for inputs made of two files).
inline std::pair<std::string_view, std::string_view> SplitTwo(std::string_view bytes) {
  const size_t at = bytes.find("\n====\n");
  if (at == std::string_view::npos) return {bytes, {}};
  return {bytes.substr(0, at), bytes.substr(at + 6)};
}

// Runs `parse`; InputError is the parser's answer to bad input, not a finding.
template <typename F>
void Expect(F&& parse) {
  try {
    parse();
  } catch (const InputError&) {
  }
}

}  // namespace rayspace::fuzz

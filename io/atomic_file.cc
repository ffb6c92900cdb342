#include "io/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <string>
#include <system_error>

#include "base/error.h"

namespace rayspace::io {
namespace {

std::filesystem::path TemporaryPathFor(const std::filesystem::path& destination) {
  static std::atomic<int> counter{0};
  // Keep the extension last: writers such as OpenImageIO pick the format from it.
  std::filesystem::path temporary = destination;
  std::string name = ".";
  name.append(destination.stem().string());
  name.append(".tmp");
  name.append(std::to_string(::getpid()));
  name.append("_");
  name.append(std::to_string(counter++));
  name.append(destination.extension().string());
  temporary.replace_filename(name);
  return temporary;
}

}  // namespace

void WriteFileAtomic(const std::filesystem::path& destination,
                     const std::function<void(const std::filesystem::path&)>& write) {
  if (destination.has_parent_path()) EnsureDirectory(destination.parent_path());
  const std::filesystem::path temporary = TemporaryPathFor(destination);
  try {
    write(temporary);
    std::filesystem::rename(temporary, destination);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
}

void WriteTextFileAtomic(const std::filesystem::path& destination, std::string_view contents) {
  WriteFileAtomic(destination, [&](const std::filesystem::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.close();
    if (!out) throw InputError(destination.string() + ": cannot write file");
  });
}

void EnsureDirectory(const std::filesystem::path& directory) {
  std::error_code error;
  std::filesystem::create_directories(directory, error);
  if (error || !std::filesystem::is_directory(directory)) {
    throw InputError(directory.string() + ": cannot create directory (" + error.message() + ")");
  }
}

}  // namespace rayspace::io

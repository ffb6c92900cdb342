// Reading a whole text file (JSON, OBJ/MTL, OpenCV FileStorage) with the checks
// every parser needs before it sees the text: the path names a readable file,
// not a folder, and holds at most limits::kMaxTextFileBytes (base/limits.h).
// The file is read in blocks and the limit checked as it grows, so a FIFO or a
// file that grows while it is read cannot exhaust memory either.
#pragma once

#include <filesystem>
#include <istream>
#include <string>
#include <string_view>

namespace rayspace::io {

// The whole file. InputError "<path>: is a directory, expected a file",
// "<path>: cannot open file", "<path>: cannot read file" or "<path>: larger than
// N bytes".
std::string ReadTextFile(const std::filesystem::path& path);

// The rest of `in`, named `name` in the errors (e.g. "<stdin>").
std::string ReadTextStream(std::istream& in, std::string_view name);

}  // namespace rayspace::io

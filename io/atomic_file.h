// Atomic file output: nothing half-written is ever left at the destination.
//
// WriteFileAtomic calls `write` with a temporary path in the destination's folder
// (so the final rename never crosses a filesystem), then renames it over the
// destination. If `write` throws, the temporary file is removed and the
// destination is untouched.
#pragma once

#include <filesystem>
#include <functional>
#include <string_view>

namespace rayspace::io {

void WriteFileAtomic(const std::filesystem::path& destination,
                     const std::function<void(const std::filesystem::path& temporary)>& write);

// Writes `contents` to `destination` atomically.
void WriteTextFileAtomic(const std::filesystem::path& destination, std::string_view contents);

// Creates `directory` (and parents) or throws InputError naming it.
void EnsureDirectory(const std::filesystem::path& directory);

}  // namespace rayspace::io

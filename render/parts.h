// Parts of one render, for spreading it over machines: part K of N (1-based) is
// the K-th of N horizontal bands of the output, rows [floor((K-1) H / N),
// floor(K H / N)) of an image of H rows. A part file is a float RGBA OpenEXR
// whose data window places the band in the full image (full window = the whole
// output) and whose header carries
//   rayspace:part      "K/N"
//   rayspace:source    a hash of the inputs (for render: SHA-1 of the layout file
//                      and of its sequence file)
//   rayspace:settings  the settings that change pixels (compact JSON)
// MergeParts assembles the N part files of one render, in any order, into the
// final image; since every pixel is a pure function of the inputs (render/tiler.h)
// and the parts hold the tiler's float values, the result has the very bytes a
// single RenderToFiles of the whole image writes.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/image_io.h"
#include "render/strip_writer.h"

namespace rayspace::render {

struct Part {
  int index = 1;  // K, 1..count
  int count = 1;  // N
};

// "K/N" with 1 <= K <= N. Throws InputError "<option>: expected K/N ..." otherwise.
Part ParsePart(std::string_view text, std::string_view option = "--part");
std::string ToString(const Part& part);  // "K/N"

// The part's items [begin, end) of `total` (rows of an image, frames, views):
// [floor((K-1) total / N), floor(K total / N)).
struct Range {
  int begin = 0;
  int end = 0;
};
Range PartRange(const Part& part, int total);

// What a part file's header records.
struct PartInfo {
  Part part;
  std::string source;    // hash of the inputs
  std::string settings;  // compact JSON
};

// The band of a part file of an image of `height` rows: its rows and the
// rayspace:* attributes. Throws InputError if the image has fewer rows than
// there are parts (a part would be empty).
Band PartBand(const PartInfo& info, int height);

// Hex SHA-1 of the files' bytes, in order (each file's size is hashed before its
// bytes). Throws InputError naming a file that cannot be read.
std::string HashFiles(const std::vector<std::filesystem::path>& files);

// The header of a part file: its part, source, settings, band and full size.
struct PartHeader {
  std::filesystem::path file;
  PartInfo info;
  int width = 0;
  int full_height = 0;
  Range rows;
};
// Throws InputError "FILE: ..." if the file cannot be opened or is not a
// rayspace part file (missing attributes, not RGBA float, a data window that is
// not the band of its part).
PartHeader ReadPartHeader(const std::filesystem::path& file);

struct MergeOptions {
  std::optional<io::PixelType> pixel_type;  // none: io::DefaultPixelTypeFor(output)
  int strip_rows = 1024;                    // rows read and written at once
  bool quiet = false;
};

// Writes the image made of `parts` (any order) to `output` atomically. Every
// header is checked before anything is written: InputError for a non-part file,
// parts of different inputs or settings or part counts or sizes, a part given
// twice, a missing part; a truncated or damaged part (found while its pixels are
// copied) is an InputError too and nothing is left at `output`. Returns the
// merged parts' common header fields (info.part = {1, N}).
PartHeader MergeParts(const std::vector<std::filesystem::path>& parts,
                      const std::filesystem::path& output, const MergeOptions& options);

}  // namespace rayspace::render

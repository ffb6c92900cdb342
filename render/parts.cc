#include "render/parts.h"

#include <OpenImageIO/hash.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <map>
#include <memory>

#include "base/error.h"
#include "io/atomic_file.h"
#include "io/progress.h"
#include "render/tiler.h"

namespace rayspace::render {
namespace {

constexpr const char* kPartAttribute = "rayspace:part";
constexpr const char* kSourceAttribute = "rayspace:source";
constexpr const char* kSettingsAttribute = "rayspace:settings";

std::optional<int> ParseInt(std::string_view text) {
  int value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || text.empty()) {
    return std::nullopt;
  }
  return value;
}

std::optional<Part> TryParsePart(std::string_view text) {
  const size_t slash = text.find('/');
  if (slash == std::string_view::npos) return std::nullopt;
  const std::optional<int> k = ParseInt(text.substr(0, slash));
  const std::optional<int> n = ParseInt(text.substr(slash + 1));
  if (!k || !n || *n < 1 || *k < 1 || *k > *n) return std::nullopt;
  return Part{*k, *n};
}

std::string Rows(const Range& rows) {
  return std::to_string(rows.begin) + ".." + std::to_string(rows.end - 1);
}

}  // namespace

Part ParsePart(std::string_view text, std::string_view option) {
  const std::optional<Part> part = TryParsePart(text);
  if (!part) {
    throw InputError(std::string(option) + ": expected K/N with 1 <= K <= N (part K of N), got \"" +
                     std::string(text) + "\"");
  }
  return *part;
}

std::string ToString(const Part& part) {
  return std::to_string(part.index) + "/" + std::to_string(part.count);
}

Range PartRange(const Part& part, int total) {
  RAYSPACE_CHECK(1 <= part.index && part.index <= part.count && total >= 0);
  const auto at = [&](int k) {
    return static_cast<int>(static_cast<int64_t>(k) * total / part.count);
  };
  return {at(part.index - 1), at(part.index)};
}

Band PartBand(const PartInfo& info, int height) {
  if (info.part.count > height) {
    throw InputError("--part " + ToString(info.part) + ": the image has " + std::to_string(height) +
                     " rows, so at most " + std::to_string(height) + " parts");
  }
  const Range rows = PartRange(info.part, height);
  return Band{rows.begin,
              rows.end,
              {{kPartAttribute, ToString(info.part)},
               {kSourceAttribute, info.source},
               {kSettingsAttribute, info.settings}}};
}

std::string HashFiles(const std::vector<std::filesystem::path>& files) {
  OIIO::SHA1 sha1;
  std::vector<char> buffer(size_t{1} << 20);
  for (const std::filesystem::path& file : files) {
    std::ifstream in(file, std::ios::binary);
    std::error_code error;
    const uintmax_t size = std::filesystem::file_size(file, error);
    if (!in || error) throw InputError(file.string() + ": cannot read file");
    const uint64_t size64 = size;
    sha1.append(&size64, sizeof(size64));
    while (in) {
      in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      sha1.append(buffer.data(), static_cast<size_t>(in.gcount()));
    }
    if (in.bad()) throw InputError(file.string() + ": cannot read file");
  }
  return sha1.digest();
}

PartHeader ReadPartHeader(const std::filesystem::path& file) {
  const std::string name = file.string();
  auto input = OIIO::ImageInput::open(name);
  if (!input) {
    const std::string reason = OIIO::geterror();
    throw InputError(name + ": cannot read image" +
                     (std::filesystem::exists(file) ? " (" + reason + ")" : " (no such file)"));
  }
  const OIIO::ImageSpec& spec = input->spec();
  const std::string part_text = spec.get_string_attribute(kPartAttribute);
  if (part_text.empty()) {
    throw InputError(name + ": " + kPartAttribute +
                     ": missing (not a part file; write one with rayspace render --part K/N)");
  }
  PartHeader header;
  header.file = file;
  const std::optional<Part> part = TryParsePart(part_text);
  if (!part) {
    throw InputError(name + ": " + kPartAttribute + ": expected K/N, got \"" + part_text + "\"");
  }
  header.info.part = *part;
  header.info.source = spec.get_string_attribute(kSourceAttribute);
  header.info.settings = spec.get_string_attribute(kSettingsAttribute);
  if (header.info.source.empty() || header.info.settings.empty()) {
    throw InputError(name + ": " +
                     (header.info.source.empty() ? kSourceAttribute : kSettingsAttribute) +
                     ": missing");
  }
  if (spec.nchannels != 4 || spec.format != OIIO::TypeDesc::FLOAT) {
    throw InputError(name + ": expected 4 float channels (RGBA) in a part file, got " +
                     std::to_string(spec.nchannels) + " " + spec.format.c_str());
  }
  if (spec.x != 0 || spec.full_x != 0 || spec.full_y != 0 || spec.width != spec.full_width ||
      spec.full_height < part->count) {
    throw InputError(name + ": the data window is not a band of whole rows of the full window");
  }
  header.width = spec.width;
  header.full_height = spec.full_height;
  header.rows = {spec.y, spec.y + spec.height};
  const Range expected = PartRange(*part, spec.full_height);
  if (header.rows.begin != expected.begin || header.rows.end != expected.end) {
    throw InputError(name + ": data window rows " + Rows(header.rows) + ", but part " + part_text +
                     " of " + std::to_string(spec.full_height) + " rows is rows " + Rows(expected));
  }
  return header;
}

PartHeader MergeParts(const std::vector<std::filesystem::path>& parts,
                      const std::filesystem::path& output, const MergeOptions& options) {
  if (parts.empty()) throw InputError("merge: no part files given");
  if (options.strip_rows < 1) throw InputError("--strip-rows: must be at least 1");
  RenderFiles files;
  files.image = output;
  files.image_type = options.pixel_type;
  CheckRenderFiles(files);
  for (const std::filesystem::path& part : parts) {
    std::error_code error;
    if (std::filesystem::equivalent(part, output, error)) {
      throw InputError(output.string() + ": -o names one of the part files");
    }
  }

  // --- Every header first.
  std::vector<PartHeader> headers;
  for (const std::filesystem::path& part : parts) headers.push_back(ReadPartHeader(part));
  const PartHeader& first = headers.front();
  const std::string first_name = first.file.string();
  std::map<int, const PartHeader*> by_index;
  for (const PartHeader& header : headers) {
    const std::string name = header.file.string();
    if (header.info.source != first.info.source) {
      throw InputError(name + ": " + kSourceAttribute + ": rendered from other inputs than " +
                       first_name + " (" + header.info.source + " vs " + first.info.source + ")");
    }
    if (header.info.settings != first.info.settings) {
      throw InputError(name + ": " + kSettingsAttribute + ": rendered with other settings than " +
                       first_name + " (" + header.info.settings + " vs " + first.info.settings +
                       ")");
    }
    if (header.info.part.count != first.info.part.count) {
      throw InputError(name + ": part " + ToString(header.info.part) + ", but " + first_name +
                       " is part " + ToString(first.info.part));
    }
    if (header.width != first.width || header.full_height != first.full_height) {
      throw InputError(name + ": image " + std::to_string(header.width) + "x" +
                       std::to_string(header.full_height) + ", but " + first_name + " is " +
                       std::to_string(first.width) + "x" + std::to_string(first.full_height));
    }
    const auto [at, inserted] = by_index.emplace(header.info.part.index, &header);
    if (!inserted) {
      throw InputError(name + ": part " + ToString(header.info.part) + " again (also " +
                       at->second->file.string() + ")");
    }
  }
  const int count = first.info.part.count;
  for (int k = 1; k <= count; ++k) {
    if (by_index.count(k) == 0) {
      std::string given;
      for (const auto& [index, header] : by_index) {
        given += (given.empty() ? "" : ", ") + ToString(header->info.part);
      }
      throw InputError("merge: part " + ToString(Part{k, count}) + " is missing (given: " + given +
                       ")");
    }
  }

  // A part cut short (the usual damage: a full disk, a killed copy) fails at its
  // last rows: read them before the output is opened.
  for (const auto& [index, header] : by_index) {
    const std::string name = header->file.string();
    auto input = OIIO::ImageInput::open(name);
    std::vector<float> row(static_cast<size_t>(first.width) * 4);
    if (!input || !input->read_scanlines(0, 0, header->rows.end - 1, header->rows.end, 0, 0, 4,
                                         OIIO::TypeDesc::FLOAT, row.data())) {
      throw InputError(name + ": truncated or damaged part file (" +
                       (input ? input->geterror() : OIIO::geterror()) + ")");
    }
  }

  // --- Pixels, band by band, strip by strip.
  const io::PixelType type = options.pixel_type.value_or(io::DefaultPixelTypeFor(output));
  io::Progress progress("merge", first.full_height, options.quiet);
  io::WriteFileAtomic(output, [&](const std::filesystem::path& temporary) {
    StripWriter writer;
    writer.Open(temporary, output.string(), first.width, first.full_height, 4, type);
    for (const auto& [index, header] : by_index) {
      const std::string name = header->file.string();
      auto input = OIIO::ImageInput::open(name);
      if (!input) throw InputError(name + ": cannot read image (" + OIIO::geterror() + ")");
      for (int y = header->rows.begin; y < header->rows.end; y += options.strip_rows) {
        const int y1 = std::min(header->rows.end, y + options.strip_rows);
        cv::Mat rows(y1 - y, first.width, CV_32FC4);
        if (!input->read_scanlines(0, 0, y, y1, 0, 0, 4, OIIO::TypeDesc::FLOAT, rows.data)) {
          throw InputError(name + ": truncated or damaged part file (" + input->geterror() + ")");
        }
        writer.Write(y, y1, rows);
        progress.Advance(y1 - y);
      }
    }
    writer.Close();
  });
  PartHeader merged = first;
  merged.file = output;
  merged.info.part = {1, count};
  merged.rows = {0, first.full_height};
  return merged;
}

}  // namespace rayspace::render

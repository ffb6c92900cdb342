#include "render/strip_writer.h"

#include <OpenImageIO/imageio.h>

#include <fstream>

#include "base/error.h"
#include "io/npy.h"

namespace rayspace::render {
namespace {

OIIO::TypeDesc OiioType(io::PixelType type) {
  switch (type) {
    case io::PixelType::kUint8:
      return OIIO::TypeDesc::UINT8;
    case io::PixelType::kUint16:
      return OIIO::TypeDesc::UINT16;
    case io::PixelType::kHalf:
      return OIIO::TypeDesc::HALF;
    case io::PixelType::kFloat:
      return OIIO::TypeDesc::FLOAT;
  }
  return OIIO::TypeDesc::FLOAT;
}

}  // namespace

struct StripWriter::Impl {
  std::unique_ptr<OIIO::ImageOutput> output;  // every format but .npy
  std::ofstream npy;
  int next_row = 0;  // .npy: the row the next strip starts at
  std::string name;  // destination, for errors
};

StripWriter::StripWriter() : impl_(std::make_unique<Impl>()) {}
StripWriter::~StripWriter() = default;

void StripWriter::Open(const std::filesystem::path& temporary, const std::string& destination,
                       int width, int height, int channels, io::PixelType type,
                       const std::optional<Band>& band,
                       const std::vector<std::string>& channel_names) {
  RAYSPACE_CHECK(channel_names.empty() || static_cast<int>(channel_names.size()) == channels);
  impl_->name = destination;
  if (io::IsNpyPath(destination)) {
    RAYSPACE_CHECK(!band, "a .npy file holds a whole image, not a band");
    if (type != io::PixelType::kFloat) {
      throw InputError(destination + ": .npy files are written as float32 only");
    }
    impl_->npy.open(temporary, std::ios::binary | std::ios::trunc);
    if (!impl_->npy) throw InputError(destination + ": cannot write .npy (cannot open)");
    const std::string header = io::NpyHeader(height, width, channels);
    impl_->npy.write(header.data(), static_cast<std::streamsize>(header.size()));
    impl_->next_row = 0;
    return;
  }
  impl_->output = OIIO::ImageOutput::create(temporary.string());
  if (!impl_->output) throw InputError(destination + ": no image writer for this extension");
  OIIO::ImageSpec spec(width, height, channels, OiioType(type));
  spec.attribute("DateTime", "");  // no timestamp: same inputs, same bytes
  if (!channel_names.empty()) {
    spec.channelnames = channel_names;
    spec.alpha_channel = -1;  // as io::WriteImage: only a channel named "A" is alpha
    for (int c = 0; c < channels; ++c) {
      if (channel_names[c] == "A") spec.alpha_channel = c;
    }
  }
  if (band) {
    RAYSPACE_CHECK(0 <= band->y_begin && band->y_begin < band->y_end && band->y_end <= height);
    spec.y = band->y_begin;
    spec.height = band->y_end - band->y_begin;
    spec.full_x = spec.full_y = 0;
    spec.full_width = width;
    spec.full_height = height;
    for (const auto& [attribute, value] : band->attributes) spec.attribute(attribute, value);
  }
  if (!impl_->output->open(temporary.string(), spec)) {
    throw InputError(destination + ": cannot write image (" + impl_->output->geterror() + ")");
  }
}

void StripWriter::Write(int y_begin, int y_end, const cv::Mat& rows) {
  const cv::Mat contiguous = rows.isContinuous() ? rows : rows.clone();
  if (!impl_->output) {
    RAYSPACE_CHECK(
        y_begin == impl_->next_row && rows.rows == y_end - y_begin,
        ".npy strips in order: rows " << y_begin << ".." << y_end << " after " << impl_->next_row);
    io::WriteNpyRows(impl_->npy, contiguous);
    if (!impl_->npy) throw InputError(impl_->name + ": cannot write .npy (write failed)");
    impl_->next_row = y_end;
    return;
  }
  if (!impl_->output->write_scanlines(y_begin, y_end, 0, OIIO::TypeDesc::FLOAT, contiguous.data)) {
    throw InputError(impl_->name + ": cannot write image (" + impl_->output->geterror() + ")");
  }
}

void StripWriter::Close() {
  if (!impl_->output) {
    impl_->npy.close();
    if (!impl_->npy) throw InputError(impl_->name + ": cannot write .npy (write failed)");
    return;
  }
  if (!impl_->output->close()) {
    throw InputError(impl_->name + ": cannot write image (" + impl_->output->geterror() + ")");
  }
}

}  // namespace rayspace::render

#include "render/strip_writer.h"

#include <OpenImageIO/imageio.h>

#include "base/error.h"

namespace rayspace::render {
namespace {

OIIO::TypeDesc OiioType(io::PixelType type) {
  switch (type) {
    case io::PixelType::kUint8: return OIIO::TypeDesc::UINT8;
    case io::PixelType::kUint16: return OIIO::TypeDesc::UINT16;
    case io::PixelType::kHalf: return OIIO::TypeDesc::HALF;
    case io::PixelType::kFloat: return OIIO::TypeDesc::FLOAT;
  }
  return OIIO::TypeDesc::FLOAT;
}

}  // namespace

struct StripWriter::Impl {
  std::unique_ptr<OIIO::ImageOutput> output;
  std::string name;  // destination, for errors
};

StripWriter::StripWriter() : impl_(std::make_unique<Impl>()) {}
StripWriter::~StripWriter() = default;

void StripWriter::Open(const std::filesystem::path& temporary, const std::string& destination,
                       int width, int height, int channels, io::PixelType type,
                       const std::optional<Band>& band) {
  impl_->name = destination;
  impl_->output = OIIO::ImageOutput::create(temporary.string());
  if (!impl_->output) throw InputError(destination + ": no image writer for this extension");
  OIIO::ImageSpec spec(width, height, channels, OiioType(type));
  spec.attribute("DateTime", "");  // no timestamp: same inputs, same bytes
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
  if (!impl_->output->write_scanlines(y_begin, y_end, 0, OIIO::TypeDesc::FLOAT,
                                      contiguous.data)) {
    throw InputError(impl_->name + ": cannot write image (" + impl_->output->geterror() + ")");
  }
}

void StripWriter::Close() {
  if (!impl_->output->close()) {
    throw InputError(impl_->name + ": cannot write image (" + impl_->output->geterror() + ")");
  }
}

}  // namespace rayspace::render

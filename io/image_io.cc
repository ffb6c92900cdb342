#include "io/image_io.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <string>

#include "base/error.h"
#include "io/atomic_file.h"

namespace rayspace::io {
namespace {

OIIO::TypeDesc OiioType(PixelType type) {
  switch (type) {
    case PixelType::kUint8: return OIIO::TypeDesc::UINT8;
    case PixelType::kUint16: return OIIO::TypeDesc::UINT16;
    case PixelType::kHalf: return OIIO::TypeDesc::HALF;
    case PixelType::kFloat: return OIIO::TypeDesc::FLOAT;
  }
  return OIIO::TypeDesc::FLOAT;
}

OIIO::TypeDesc OiioTypeOfMat(const cv::Mat& image) {
  switch (image.depth()) {
    case CV_8U: return OIIO::TypeDesc::UINT8;
    case CV_16U: return OIIO::TypeDesc::UINT16;
    case CV_32F: return OIIO::TypeDesc::FLOAT;
    default: break;
  }
  RAYSPACE_CHECK(false, "WriteImage supports CV_8U, CV_16U and CV_32F, got depth " << image.depth());
}

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

}  // namespace

cv::Mat ReadImage(const std::filesystem::path& path, PixelType type) {
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) {
    const std::string reason = OIIO::geterror();
    throw InputError(path.string() + ": cannot read image" +
                     (std::filesystem::exists(path) ? " (" + reason + ")" : " (no such file)"));
  }
  const OIIO::ImageSpec& spec = input->spec();
  int cv_depth = CV_32F;
  if (type == PixelType::kUint8) cv_depth = CV_8U;
  if (type == PixelType::kUint16) cv_depth = CV_16U;
  const PixelType read_type = type == PixelType::kHalf ? PixelType::kFloat : type;
  cv::Mat image(spec.height, spec.width, CV_MAKETYPE(cv_depth, spec.nchannels));
  if (!input->read_image(0, 0, 0, spec.nchannels, OiioType(read_type), image.data)) {
    throw InputError(path.string() + ": cannot decode image (" + input->geterror() + ")");
  }
  return image;
}

ImageHeader ReadImageHeader(const std::filesystem::path& path) {
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) {
    throw InputError(path.string() + ": cannot read image" +
                     (std::filesystem::exists(path) ? " (" + OIIO::geterror() + ")"
                                                    : " (no such file)"));
  }
  const OIIO::ImageSpec& spec = input->spec();
  return {spec.width, spec.height, spec.nchannels};
}

PixelType DefaultPixelTypeFor(const std::filesystem::path& path) {
  const std::string extension = Lower(path.extension().string());
  if (extension == ".exr") return PixelType::kHalf;
  if (extension == ".tif" || extension == ".tiff") return PixelType::kUint16;
  return PixelType::kUint8;
}

void WriteImage(const std::filesystem::path& path, const cv::Mat& image, PixelType file_type) {
  RAYSPACE_CHECK(!image.empty(), "WriteImage of an empty image to " << path);
  const std::string extension = Lower(path.extension().string());
  const bool integer_only = extension == ".png" || extension == ".jpg" || extension == ".jpeg";
  if (integer_only && (file_type == PixelType::kHalf || file_type == PixelType::kFloat)) {
    throw InputError(path.string() + ": " + extension + " files hold 8/16-bit integers, not float");
  }
  if ((extension == ".jpg" || extension == ".jpeg") && file_type != PixelType::kUint8) {
    throw InputError(path.string() + ": JPEG files hold 8-bit pixels only");
  }
  const cv::Mat contiguous = image.isContinuous() ? image : image.clone();
  OIIO::ImageSpec spec(contiguous.cols, contiguous.rows, contiguous.channels(),
                       OiioType(file_type));
  // Same inputs, same output bytes: OpenImageIO would stamp the current time into
  // EXR and TIFF headers; a fixed empty value keeps files reproducible.
  spec.attribute("DateTime", "");
  WriteFileAtomic(path, [&](const std::filesystem::path& temporary) {
    auto output = OIIO::ImageOutput::create(temporary.string());
    if (!output) throw InputError(path.string() + ": no image writer for this extension");
    if (!output->open(temporary.string(), spec)) {
      throw InputError(path.string() + ": cannot write image (" + output->geterror() + ")");
    }
    if (!output->write_image(OiioTypeOfMat(contiguous), contiguous.data) || !output->close()) {
      throw InputError(path.string() + ": cannot write image (" + output->geterror() + ")");
    }
  });
}

}  // namespace rayspace::io

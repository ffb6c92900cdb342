#include "io/image_io.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>
#include <dlfcn.h>
#include <png.h>

#include <algorithm>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "base/error.h"
#include "base/limits.h"
#include "io/atomic_file.h"
#include "io/npy.h"

// --- libpng without chatter ---------------------------------------------------
// libpng prints "libpng error: ..." to stderr whenever a png_struct has no error
// handler, or its handler returns instead of long-jumping (png_error then falls
// back to its default handler, which prints), and "libpng warning: ..." without
// a warning handler. OpenImageIO 2.4's handler records the message (it ends up
// in our InputError) and returns, so a truncated PNG printed a line before
// rayspace's own one-line error. The definitions below take precedence over
// libpng's for every caller in the process (the dynamic linker binds to the
// executable first, or, in librayspace.so, which exports it through
// cli/librayspace.map, to the first library of its dlopen group): png_set_error_fn, which libpng's
// create functions also go through, installs a handler that calls the caller's own (to record) and
// then long-jumps as libpng requires, and a warning handler that prints nothing.
namespace {
std::mutex png_handlers_mutex;
std::unordered_map<const void*, png_error_ptr>& PngHandlers() {
  static auto* handlers = new std::unordered_map<const void*, png_error_ptr>();  // never freed:
  return *handlers;  // libpng may call it during static destruction
}
extern "C" void QuietPngError(png_structp png, png_const_charp message) {
  png_error_ptr original = nullptr;
  {
    std::lock_guard<std::mutex> lock(png_handlers_mutex);
    const auto it = PngHandlers().find(png);
    if (it != PngHandlers().end()) original = it->second;
  }
  if (original != nullptr) original(png, message);  // may long-jump itself
  png_longjmp(png, 1);
}
extern "C" void QuietPngWarning(png_structp, png_const_charp) {}
}  // namespace

extern "C" void png_set_error_fn(png_structrp png, png_voidp error_ptr, png_error_ptr error_fn,
                                 png_error_ptr warn_fn) {
  using Set = void (*)(png_structrp, png_voidp, png_error_ptr, png_error_ptr);
  static const Set real = reinterpret_cast<Set>(dlsym(RTLD_NEXT, "png_set_error_fn"));
  if (png != nullptr) {
    std::lock_guard<std::mutex> lock(png_handlers_mutex);
    if (error_fn != nullptr && error_fn != QuietPngError) {
      PngHandlers()[png] = error_fn;
    } else {
      PngHandlers().erase(png);
    }
  }
  real(png, error_ptr, QuietPngError, warn_fn != nullptr ? warn_fn : QuietPngWarning);
}

namespace rayspace::io {
namespace {

OIIO::TypeDesc OiioType(PixelType type) {
  switch (type) {
    case PixelType::kUint8:
      return OIIO::TypeDesc::UINT8;
    case PixelType::kUint16:
      return OIIO::TypeDesc::UINT16;
    case PixelType::kHalf:
      return OIIO::TypeDesc::HALF;
    case PixelType::kFloat:
      return OIIO::TypeDesc::FLOAT;
  }
  return OIIO::TypeDesc::FLOAT;
}

OIIO::TypeDesc OiioTypeOfMat(const cv::Mat& image) {
  switch (image.depth()) {
    case CV_8U:
      return OIIO::TypeDesc::UINT8;
    case CV_16U:
      return OIIO::TypeDesc::UINT16;
    case CV_32F:
      return OIIO::TypeDesc::FLOAT;
    default:
      break;
  }
  RAYSPACE_CHECK(false,
                 "WriteImage supports CV_8U, CV_16U and CV_32F, got depth " << image.depth());
}

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// Opens `path` for reading and checks its header against the limits before
// anything is allocated for the pixels.
std::unique_ptr<OIIO::ImageInput> OpenImage(const std::filesystem::path& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    throw InputError(path.string() + ": cannot read image (no such file)");
  }
  if (std::filesystem::is_directory(path, error)) {
    throw InputError(path.string() + ": cannot read image (is a directory)");
  }
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) {
    throw InputError(path.string() + ": cannot read image (" + FirstLine(OIIO::geterror()) + ")");
  }
  const OIIO::ImageSpec& spec = input->spec();
  if (spec.depth > 1) throw InputError(path.string() + ": volume images are not supported");
  limits::CheckImageSize(spec.width, spec.height, spec.nchannels, path.string());
  return input;
}

}  // namespace

bool IsNpyPath(const std::filesystem::path& path) {
  return Lower(path.extension().string()) == ".npy";
}

cv::Mat ReadImage(const std::filesystem::path& path, PixelType type) {
  if (IsNpyPath(path)) {
    const cv::Mat values = ReadNpy(path);
    if (type == PixelType::kFloat || type == PixelType::kHalf) return values;
    cv::Mat out;
    values.convertTo(out, type == PixelType::kUint8 ? CV_8U : CV_16U,
                     type == PixelType::kUint8 ? 255.0 : 65535.0);
    return out;
  }
  auto input = OpenImage(path);
  const OIIO::ImageSpec& spec = input->spec();
  int cv_depth = CV_32F;
  if (type == PixelType::kUint8) cv_depth = CV_8U;
  if (type == PixelType::kUint16) cv_depth = CV_16U;
  const PixelType read_type = type == PixelType::kHalf ? PixelType::kFloat : type;
  cv::Mat image(spec.height, spec.width, CV_MAKETYPE(cv_depth, spec.nchannels));
  if (!input->read_image(0, 0, 0, spec.nchannels, OiioType(read_type), image.data)) {
    throw InputError(path.string() + ": cannot decode image (" + FirstLine(input->geterror()) +
                     ")");
  }
  return image;
}

cv::Mat ReadImageChannels(const std::filesystem::path& path,
                          const std::vector<std::string>& channel_names, PixelType type) {
  RAYSPACE_CHECK(!channel_names.empty());
  const int wanted = static_cast<int>(channel_names.size());
  std::vector<int> source(channel_names.size());
  for (int c = 0; c < wanted; ++c) source[c] = c;
  bool by_name = false;
  if (!IsNpyPath(path)) {
    // By name where the file has any of the names; a file without them (PNG, or
    // OpenImageIO's default R, G, B, ...) is taken in stored order.
    const auto input = OpenImage(path);
    const OIIO::ImageSpec& spec = input->spec();
    const bool named = std::any_of(channel_names.begin(), channel_names.end(),
                                   [&](const std::string& n) { return spec.channelindex(n) >= 0; });
    if (named) {
      by_name = true;
      for (int c = 0; c < wanted; ++c) {
        source[c] = spec.channelindex(channel_names[c]);
        if (source[c] < 0) {
          throw InputError(path.string() + ": no channel \"" + channel_names[c] + "\"");
        }
      }
    }
  }
  const cv::Mat image = ReadImage(path, type);
  if (!by_name && image.channels() != wanted) {
    throw InputError(path.string() + ": " + std::to_string(image.channels()) +
                     " channels, expected " + std::to_string(wanted));
  }
  std::vector<int> from_to;
  for (int c = 0; c < wanted; ++c) {
    from_to.push_back(source[c]);
    from_to.push_back(c);
  }
  cv::Mat out(image.rows, image.cols, CV_MAKETYPE(image.depth(), wanted));
  cv::mixChannels(&image, 1, &out, 1, from_to.data(), from_to.size() / 2);
  return out;
}

ImageHeader ReadImageHeader(const std::filesystem::path& path) {
  if (IsNpyPath(path)) {
    const NpyShape shape = ReadNpyShape(path);
    return {shape.width, shape.height, shape.channels};
  }
  auto input = OpenImage(path);
  const OIIO::ImageSpec& spec = input->spec();
  return {spec.width, spec.height, spec.nchannels};
}

std::optional<PixelType> PixelTypeFromName(std::string_view name) {
  if (name.empty()) return std::nullopt;
  for (PixelType type :
       {PixelType::kUint8, PixelType::kUint16, PixelType::kHalf, PixelType::kFloat}) {
    if (name == PixelTypeName(type)) return type;
  }
  throw InputError("--pixel-type: expected uint8, uint16, half or float, got \"" +
                   std::string(name) + "\"");
}

std::string_view PixelTypeName(PixelType type) {
  switch (type) {
    case PixelType::kUint8:
      return "uint8";
    case PixelType::kUint16:
      return "uint16";
    case PixelType::kHalf:
      return "half";
    case PixelType::kFloat:
      return "float";
  }
  return "float";
}

PixelType DefaultPixelTypeFor(const std::filesystem::path& path) {
  const std::string extension = Lower(path.extension().string());
  if (extension == ".exr") return PixelType::kHalf;
  if (extension == ".tif" || extension == ".tiff") return PixelType::kUint16;
  return PixelType::kUint8;
}

void WriteImage(const std::filesystem::path& path, const cv::Mat& image, PixelType file_type,
                const std::vector<std::string>& channel_names) {
  RAYSPACE_CHECK(!image.empty(), "WriteImage of an empty image to " << path);
  RAYSPACE_CHECK(
      channel_names.empty() || static_cast<int>(channel_names.size()) == image.channels(),
      channel_names.size() << " channel names for " << image.channels() << " channels");
  if (IsNpyPath(path)) {
    if (file_type != PixelType::kFloat) {
      throw InputError(path.string() + ": .npy files are written as float32 only");
    }
    cv::Mat values = image;
    if (image.depth() != CV_32F) {
      image.convertTo(values, CV_32F, image.depth() == CV_8U ? 1.0 / 255.0 : 1.0 / 65535.0);
    }
    WriteFileAtomic(path, [&](const std::filesystem::path& temporary) {
      std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
      const std::string header = NpyHeader(values.rows, values.cols, values.channels());
      out.write(header.data(), static_cast<std::streamsize>(header.size()));
      WriteNpyRows(out, values);
      out.close();
      if (!out) throw InputError(path.string() + ": cannot write .npy (write failed)");
    });
    return;
  }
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
  if (!channel_names.empty()) {
    spec.channelnames = channel_names;
    spec.alpha_channel = -1;  // names that are not R, G, B, A: no channel is alpha
    for (int c = 0; c < image.channels(); ++c) {
      if (channel_names[c] == "A") spec.alpha_channel = c;
    }
  }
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

// Image files through OpenImageIO (PNG, JPEG, TIFF, EXR, ...), as cv::Mat.
//
// Channel order in rayspace is the file's own: RGB or RGBA, not OpenCV's BGR.
// Pixel values keep the file's meaning when read as float: 8/16-bit files map to
// [0, 1]; float files (EXR depth maps) are read unchanged.
//
// A ".npy" extension means a NumPy array (io/npy.h): float32, shape H x W x C, no
// channel names; it is read and written here like any other image file.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

namespace rayspace::io {

enum class PixelType { kUint8, kUint16, kHalf, kFloat };

// Reads `path`. kUint8 -> CV_8UC(n), kUint16 -> CV_16UC(n), kFloat -> CV_32FC(n)
// (kHalf reads as float). Throws InputError naming the file if it is missing or
// unreadable.
cv::Mat ReadImage(const std::filesystem::path& path, PixelType type = PixelType::kFloat);

// The channels named `channel_names`, in that order, of `path` (as ReadImage).
// Formats that store names (EXR lists them alphabetically, whatever order they were
// written in) are read by name: InputError naming the file and the channel if one
// is missing. Formats without names (.npy, PNG, ...) must have exactly that many
// channels and are returned as stored.
cv::Mat ReadImageChannels(const std::filesystem::path& path,
                          const std::vector<std::string>& channel_names,
                          PixelType type = PixelType::kFloat);

// Width, height and channel count of `path` without reading the pixels.
struct ImageHeader {
  int width = 0;
  int height = 0;
  int channels = 0;
};
ImageHeader ReadImageHeader(const std::filesystem::path& path);

// Writes `image` (CV_8U, CV_16U or CV_32F; 1 to 6 channels, RGB(A) order) to
// `path` atomically, in the format its extension names, converting the pixel
// values to `file_type` (float [0,1] <-> integer full range). Throws InputError if
// the format cannot hold `file_type` (e.g. PNG half, .npy anything but float) or the
// file cannot be written. `channel_names` (empty, or one per channel) name the
// channels in formats that store names (EXR, TIFF; no channel is then alpha unless
// one is named "A"); empty keeps OpenImageIO's R, G, B, A, channel4, ... Formats
// without names (PNG, JPEG, .npy) ignore them.
void WriteImage(const std::filesystem::path& path, const cv::Mat& image, PixelType file_type,
                const std::vector<std::string>& channel_names = {});

// True for a ".npy" path (a NumPy array, io/npy.h), whatever the case of the extension.
bool IsNpyPath(const std::filesystem::path& path);

// "uint8", "uint16", "half", "float" (the CLI's --pixel-type) and back; an empty
// name is none. Throws InputError for any other name.
std::optional<PixelType> PixelTypeFromName(std::string_view name);
std::string_view PixelTypeName(PixelType type);

// The default file pixel type for an extension: EXR -> half, TIFF -> uint16,
// everything else -> uint8.
PixelType DefaultPixelTypeFor(const std::filesystem::path& path);

}  // namespace rayspace::io

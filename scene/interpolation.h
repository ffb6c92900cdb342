// Interpolation: the kernel that reads a source image between its pixels (the
// light field's lookups and the tiler's copy path, render/source_image.h).
#pragma once

#include <optional>
#include <string_view>

namespace rayspace::scene {

enum class Interpolation {
  kBilinear,  // 2x2 taps
  kBicubic,   // Keys cubic convolution, a = -0.5 (OpenCV INTER_CUBIC), 4x4 taps
  kLanczos3,  // windowed sinc sinc(x) sinc(x / 3), |x| < 3, normalised; 6x6 taps
};

// "bilinear", "bicubic", "lanczos3".
constexpr std::string_view ToString(Interpolation kernel) {
  switch (kernel) {
    case Interpolation::kBilinear:
      return "bilinear";
    case Interpolation::kBicubic:
      return "bicubic";
    case Interpolation::kLanczos3:
      return "lanczos3";
  }
  return "bilinear";
}

// The kernel ToString names; none for any other name.
constexpr std::optional<Interpolation> ParseInterpolation(std::string_view name) {
  for (Interpolation kernel :
       {Interpolation::kBilinear, Interpolation::kBicubic, Interpolation::kLanczos3}) {
    if (ToString(kernel) == name) return kernel;
  }
  return std::nullopt;
}

// What a message expects.
inline constexpr std::string_view kInterpolationNames = "bilinear, bicubic or lanczos3";

// Minification: how a source image is read where an output sample's footprint
// in it spans more than one source pixel (render/mip_pyramid.h).
enum class Minification {
  kNone,  // the kernel on the full-resolution image alone (aliases when zoomed out)
  kMip,   // the kernel on the image's 2x box-filtered levels, trilinear between two
};

// "none", "mip".
constexpr std::string_view ToString(Minification minification) {
  return minification == Minification::kMip ? "mip" : "none";
}

// The minification ToString names; none for any other name.
constexpr std::optional<Minification> ParseMinification(std::string_view name) {
  for (Minification minification : {Minification::kNone, Minification::kMip}) {
    if (ToString(minification) == name) return minification;
  }
  return std::nullopt;
}

// What a message expects.
inline constexpr std::string_view kMinificationNames = "mip or none";

}  // namespace rayspace::scene

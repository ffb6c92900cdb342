// The source-image kernels (render/source_image.h): bilinear, bicubic (Keys,
// a = -0.5) and Lanczos-3 on constant, linear and smooth 8-bit images; partition
// of unity, border clamping, ringing clamped to [0, 1].
#include "render/source_image.h"

#include <gtest/gtest.h>

#include "render/copy_path.h"

#include <cmath>
#include <functional>
#include <vector>

namespace rayspace::render {
namespace {

using scene::Interpolation;

constexpr Interpolation kKernels[] = {Interpolation::kBilinear, Interpolation::kBicubic,
                                      Interpolation::kLanczos3};

// An 8-bit RGB image with channel c of pixel (x, y) = value(x, y, c).
struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  Image(int w, int h, const std::function<int(int, int, int)>& value)
      : width(w), height(h), rgb(static_cast<size_t>(w) * h * 3) {
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        for (int c = 0; c < 3; ++c) rgb[(static_cast<size_t>(y) * w + x) * 3 + c] = value(x, y, c);
      }
    }
  }
  Eigen::Vector3f At(Interpolation kernel, double x, double y) const {
    return SampleRgb8(kernel, rgb.data(), width, height, x, y);
  }
};

// Sub-pixel positions over the whole image, borders included.
std::vector<Eigen::Vector2d> Positions(const Image& image, double step) {
  std::vector<Eigen::Vector2d> positions;
  for (double y = -0.5; y <= image.height - 0.5; y += step) {
    for (double x = -0.5; x <= image.width - 0.5; x += step) positions.emplace_back(x, y);
  }
  return positions;
}

TEST(SourceImage, BilinearIsBilinearRgb8Bit4Bit) {
  const Image image(13, 9, [](int x, int y, int c) { return (x * 37 + y * 11 + c * 5) % 256; });
  for (const Eigen::Vector2d& p : Positions(image, 0.37)) {
    const Eigen::Vector3f want = BilinearRgb8(image.rgb.data(), 13, 9, p.x(), p.y());
    EXPECT_EQ(image.At(Interpolation::kBilinear, p.x(), p.y()), want);
    float acc[4] = {0.5f, 0.25f, 0.125f, 0};
    AddSampleRgb8(Interpolation::kBilinear, image.rgb.data(), 13, 9, p.x(), p.y(), 0.75f, acc);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(acc[c], 0.5f / (1 << c) + 0.75f * want[c]);
  }
}

TEST(SourceImage, EveryKernelIsExactOnAConstantImage) {
  const Image image(11, 8, [](int, int, int c) { return 40 + 90 * c; });
  for (Interpolation kernel : kKernels) {
    for (const Eigen::Vector2d& p : Positions(image, 0.23)) {
      const Eigen::Vector3f got = image.At(kernel, p.x(), p.y());
      for (int c = 0; c < 3; ++c) {
        // Weights summing to 1 in double, one rounding to float.
        EXPECT_NEAR(got[c], (40 + 90 * c) / 255.0f, 1e-6f) << ToString(kernel);
      }
    }
  }
}

TEST(SourceImage, BicubicAndLanczosReproduceALinearRampInside) {
  // value = 10 + 7 x + 5 y (+ 20 per channel): at most 10 + 7 * 19 + 5 * 11 + 40 = 238.
  const Image image(20, 12, [](int x, int y, int c) { return 10 + 7 * x + 5 * y + 20 * c; });
  // Inside: every tap of the kernel in the image (no border clamp): bilinear
  // everywhere, bicubic from 1 to size - 2, Lanczos-3 from 2 to size - 3.
  struct Case {
    Interpolation kernel;
    int margin;
    double tolerance;  // in 8-bit levels
  };
  // Bilinear and bicubic reproduce degree 1 exactly (float rounding only);
  // normalised Lanczos-3 only to within 0.02 px of the position (its weights'
  // first moment, at most 0.0200 px at t = 0.77), i.e. 0.02 * (7 + 5) levels here.
  for (const Case& c :
       {Case{Interpolation::kBilinear, 0, 1e-3}, Case{Interpolation::kBicubic, 1, 1e-3},
        Case{Interpolation::kLanczos3, 2, 0.02 * 12}}) {
    double worst = 0;
    for (double y = c.margin; y <= image.height - 1 - c.margin; y += 0.19) {
      for (double x = c.margin; x <= image.width - 1 - c.margin; x += 0.17) {
        const Eigen::Vector3f got = image.At(c.kernel, x, y);
        for (int ch = 0; ch < 3; ++ch) {
          worst = std::max(worst, std::abs(got[ch] * 255.0 - (10 + 7 * x + 5 * y + 20 * ch)));
        }
      }
    }
    EXPECT_LT(worst, c.tolerance) << ToString(c.kernel);
    if (c.kernel == Interpolation::kLanczos3) {
      EXPECT_GT(worst, 1e-3);  // not exact: see above
    }
  }
}

TEST(SourceImage, WeightsArePartitionsOfUnity) {
  // sum over impulse positions q of (sample of "background + impulse at q" - background)
  // is the impulse times the sum of the weights: 1 for every kernel and position.
  constexpr int kSize = 12, kBackground = 100, kImpulse = 120;
  for (Interpolation kernel : kKernels) {
    for (const Eigen::Vector2d& p : {Eigen::Vector2d(5.3, 6.8), Eigen::Vector2d(4.5, 5.5),
                                     Eigen::Vector2d(6, 5.1), Eigen::Vector2d(0.4, 11.2)}) {
      double sum = 0;
      for (int qy = 0; qy < kSize; ++qy) {
        for (int qx = 0; qx < kSize; ++qx) {
          const Image image(kSize, kSize, [&](int x, int y, int) {
            return kBackground + (x == qx && y == qy ? kImpulse : 0);
          });
          sum += image.At(kernel, p.x(), p.y())[0] * 255.0 - kBackground;
        }
      }
      EXPECT_NEAR(sum / kImpulse, 1.0, 1e-4) << ToString(kernel) << " at " << p.transpose();
    }
  }
}

TEST(SourceImage, BordersClampToTheEdgePixelsAndRingingIsClamped) {
  // A step from 0 to 255 at x = 5.5: bicubic and Lanczos overshoot on both sides.
  const Image step(12, 6, [](int x, int, int) { return x < 6 ? 0 : 255; });
  const Image ramp(12, 6, [](int x, int y, int c) { return 19 * x + 7 * y + c; });
  for (Interpolation kernel : kKernels) {
    float lowest = 1, highest = 0;
    for (const Eigen::Vector2d& p : Positions(step, 0.11)) {
      const Eigen::Vector3f v = step.At(kernel, p.x(), p.y());
      lowest = std::min(lowest, v.minCoeff());
      highest = std::max(highest, v.maxCoeff());
    }
    EXPECT_EQ(lowest, 0.0f) << ToString(kernel);
    // Bilinear does not ring (its float weights may sum to 1 + 1 ulp, not clamped,
    // as before); the others' overshoot is clamped to exactly 1.
    EXPECT_LE(highest, 1.0f + 1e-6f) << ToString(kernel);
    if (kernel != Interpolation::kBilinear) {
      EXPECT_EQ(highest, 1.0f) << ToString(kernel);
    }
    // Positions outside [0, size - 1] read as the nearest edge position; the edge
    // pixels themselves exactly.
    for (double y : {0.0, 2.4, 5.0}) {
      EXPECT_EQ(ramp.At(kernel, -0.5, y), ramp.At(kernel, 0, y)) << ToString(kernel);
      EXPECT_EQ(ramp.At(kernel, 11.5, y), ramp.At(kernel, 11, y)) << ToString(kernel);
    }
    EXPECT_EQ(ramp.At(kernel, 3.2, -0.5), ramp.At(kernel, 3.2, 0)) << ToString(kernel);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(ramp.At(kernel, 0, 0)[c], c / 255.0f, 1e-6f) << ToString(kernel);
      EXPECT_NEAR(ramp.At(kernel, 11, 5)[c], (209 + 35 + c) / 255.0f, 1e-6f) << ToString(kernel);
    }
  }
}

// PSNR (dB, peak 1) of a kernel's samples of an 8-bit image of a smooth texture
// against the texture itself, at sub-pixel offsets away from the border.
double SmoothTexturePsnr(Interpolation kernel) {
  // Wavelengths of 7 and 9 pixels: well below Nyquist, where kernels differ.
  auto texture = [](double x, double y, int c) {
    return 0.5 + 0.35 * std::sin(0.9 * x + 0.3 * c) * std::cos(0.7 * y - 0.2 * c);
  };
  const Image image(64, 48, [&](int x, int y, int c) {
    return static_cast<int>(std::lround(255 * texture(x, y, c)));
  });
  double squared = 0;
  int count = 0;
  for (double y = 4.13; y < 43; y += 0.61) {
    for (double x = 4.07; x < 59; x += 0.53) {
      const Eigen::Vector3f got = image.At(kernel, x, y);
      for (int c = 0; c < 3; ++c) squared += std::pow(got[c] - texture(x, y, c), 2);
      count += 3;
    }
  }
  return 10 * std::log10(count / squared);
}

TEST(SourceImage, BicubicAndLanczosAreCloserToASmoothTextureThanBilinear) {
  const double bilinear = SmoothTexturePsnr(Interpolation::kBilinear);
  const double bicubic = SmoothTexturePsnr(Interpolation::kBicubic);
  const double lanczos = SmoothTexturePsnr(Interpolation::kLanczos3);
  // Measured: bilinear 34.3 dB, bicubic 50.9 dB, Lanczos-3 54.2 dB (the 8-bit
  // rounding of the source alone bounds it near 59 dB).
  std::printf("smooth texture PSNR: bilinear %.2f dB, bicubic %.2f dB, lanczos3 %.2f dB\n",
              bilinear, bicubic, lanczos);
  EXPECT_GT(bicubic, bilinear + 5);
  EXPECT_GT(lanczos, bilinear + 5);
}

// The copy path's kernel at given positions (render::InteriorBilinearAt, which
// the plane proxy writes rows with): where it writes, SampleRgb8's bilinear bit
// for bit with alpha 1; it leaves exactly the positions whose taps leave the
// image (or are not finite), and at most kBilinearAtMax a call.
TEST(SourceImage, InteriorBilinearAtIsBilinearRgb8WhereItWrites) {
  const Image image(23, 11, [](int x, int y, int c) { return (x * 37 + y * 91 + c * 53) % 256; });
  std::vector<double> sx, sy;
  for (double y = -0.9; y <= image.height; y += 0.37) {
    for (double x = -0.9; x <= image.width; x += 0.29) {
      sx.push_back(x);
      sy.push_back(y);
    }
  }
  sx.push_back(std::nan(""));
  sy.push_back(3);
  while (sx.size() % kBilinearAtMax != 0) {
    sx.push_back(5.25);
    sy.push_back(4.5);
  }
  int written = 0, left = 0;
  for (size_t begin = 0; begin < sx.size(); begin += kBilinearAtMax) {
    std::vector<cv::Vec4f> out(kBilinearAtMax, cv::Vec4f(-1, -1, -1, -1));
    const uint32_t rest =
        InteriorBilinearAt(image.rgb.data(), image.width, image.height, sx.data() + begin,
                           sy.data() + begin, kBilinearAtMax, out.data());
    for (int i = 0; i < kBilinearAtMax; ++i) {
      const double x = sx[begin + i], y = sy[begin + i];
      const bool interior = x >= 0 && y >= 0 && x < image.width - 1 && y < image.height - 1;
      // The last row's interior taps may be left (the kernel's 8-byte reads).
      if (!interior || static_cast<int>(y) < image.height - 2) {
        EXPECT_EQ(((rest >> i) & 1) != 0, !interior) << x << " " << y;
      }
      if (((rest >> i) & 1) != 0) {
        EXPECT_EQ(out[i], cv::Vec4f(-1, -1, -1, -1)) << "left, but written";
        ++left;
        continue;
      }
      const Eigen::Vector3f want = BilinearRgb8(image.rgb.data(), image.width, image.height, x, y);
      for (int c = 0; c < 3; ++c) EXPECT_EQ(out[i][c], want[c]) << x << " " << y;
      EXPECT_EQ(out[i][3], 1.0f);
      ++written;
    }
  }
  EXPECT_GT(written, 1000);
  EXPECT_GT(left, 100);
  EXPECT_THROW(InteriorBilinearAt(image.rgb.data(), image.width, image.height, sx.data(), sy.data(),
                                  kBilinearAtMax + 1, nullptr),
               std::exception);
}

}  // namespace
}  // namespace rayspace::render

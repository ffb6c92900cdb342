// Minification (render/mip_pyramid.h) through a light field: a checkerboard view
// zoomed out 4x by a copy fragment and by the plane proxy's ray triangles is
// box-filtered grey with mip levels and aliases without them; footprints of at
// most one source pixel give the same bytes either way; thread counts and tile
// sizes do not change the bytes.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>

#include "io/image_io.h"
#include "lightfield/light_field.h"
#include "mosaic/layout.h"
#include "mosaic/ray_mesh.h"
#include "render/tiler.h"
#include "tests/mosaic/test_doubles.h"
#include "tests/temp_dir.h"

namespace rayspace::lightfield {
namespace {

namespace fs = std::filesystem;

constexpr int kViewWidth = 256, kViewHeight = 192;
constexpr int kOutputWidth = 60, kOutputHeight = 44;

// One nadir view over z = 0 whose image is a checkerboard of `square`-pixel
// squares of 0 and 255 (its ideal 4x box filter is 127.5 / 255 everywhere).
calib::Sequence CheckerSequence(const fs::path& dir, int square) {
  calib::Sequence sequence = mosaic::testing::MakeSequence(
      {mosaic::testing::NadirCamera({0, 0, 20}, kViewWidth, kViewHeight, 40)});
  cv::Mat image(kViewHeight, kViewWidth, CV_8UC3);
  for (int y = 0; y < kViewHeight; ++y) {
    for (int x = 0; x < kViewWidth; ++x) {
      const uint8_t v = ((x / square + y / square) % 2 == 0) ? 255 : 0;
      image.at<cv::Vec3b>(y, x) = cv::Vec3b(v, v, v);
    }
  }
  sequence.views[0].image = dir / "checker.png";
  io::WriteImage(sequence.views[0].image, image, io::PixelType::kUint8);
  return sequence;
}

// The view placed at output = `scale` * rotation(7 deg) * source + (2, 3): a
// unit output pixel spans 1 / scale source pixels.
mosaic::RayMesh PlacedMesh(const calib::Sequence& sequence, double scale) {
  mosaic::Layout layout;
  layout.where = "test.json";
  layout.width = kOutputWidth;
  layout.height = kOutputHeight;
  layout.cell_px = 8;
  mosaic::FragmentSpec f;
  f.kind = mosaic::FragmentKind::kView;
  f.view = "0000";
  f.output_from_fragment = mosaic::MakePlacement({2, 3}, 7, {scale, scale});
  layout.fragments.push_back(f);
  return mosaic::BuildMesh(layout, sequence);
}

struct Rendered {
  render::RenderResult result;
  double mean = 0, stddev = 0;  // of the red channel over pixels of alpha 1
  int opaque = 0;
};

// A render of `mesh` through a plane-proxy light field (k = 1) over `sequence`.
Rendered RenderField(const calib::Sequence& sequence, const mosaic::RayMesh& mesh,
                     scene::Minification minification, bool copy,
                     scene::Interpolation kernel = scene::Interpolation::kBilinear,
                     int supersampling = 1, int tile_px = 64) {
  LightFieldOptions options;
  options.views = 1;
  options.proxy = DepthProxy::kPlane;
  options.plane = glc::PlaneAtZ(0);
  options.interpolation = kernel;
  options.minification = minification;
  const LightField field(sequence, options);
  render::RenderOptions render_options;
  render_options.quiet = true;
  render_options.use_copy_path = copy;
  render_options.supersampling = supersampling;
  render_options.tile_px = tile_px;
  Rendered r;
  r.result = render::Render(mesh, field, &field, render_options);
  double sum = 0, squares = 0;
  for (int y = 0; y < r.result.rgba.rows; ++y) {
    for (int x = 0; x < r.result.rgba.cols; ++x) {
      const cv::Vec4f p = r.result.rgba.at<cv::Vec4f>(y, x);
      if (p[3] != 1.0f) continue;
      sum += p[0];
      squares += double(p[0]) * p[0];
      ++r.opaque;
    }
  }
  if (r.opaque > 0) {
    r.mean = sum / r.opaque;
    r.stddev = std::sqrt(std::max(0.0, squares / r.opaque - r.mean * r.mean));
  }
  return r;
}

bool SameBytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && a.isContinuous() && b.isContinuous() &&
         std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

TEST(Minification, ZoomedOutCheckerboardIsGreyWithMipAndAliasesWithout) {
  const test_support::TempDir dir;
  for (int square : {1, 2}) {
    const calib::Sequence sequence = CheckerSequence(dir.path(), square);
    const mosaic::RayMesh mesh = PlacedMesh(sequence, 0.25);
    for (bool copy : {true, false}) {
      for (scene::Interpolation kernel :
           {scene::Interpolation::kBilinear, scene::Interpolation::kBicubic,
            scene::Interpolation::kLanczos3}) {
        SCOPED_TRACE(std::string(copy ? "copy path" : "light field") + ", " +
                     std::string(ToString(kernel)) + ", square " + std::to_string(square));
        const Rendered mip = RenderField(sequence, mesh, scene::Minification::kMip, copy, kernel);
        const Rendered none = RenderField(sequence, mesh, scene::Minification::kNone, copy, kernel);
        if (copy) {
          EXPECT_EQ(mip.result.stats.copy_pixels,
                    mip.result.stats.pixels - mip.result.stats.uncovered_pixels);
        } else {
          EXPECT_EQ(mip.result.stats.copy_pixels, 0);
        }
        EXPECT_GT(mip.opaque, 1800);  // 1900 of the 60 x 44 pixels see the rotated view
        EXPECT_EQ(mip.opaque, none.opaque);
        // The 4x box filter of either checkerboard is 127.5 / 255; the levels
        // round each 2x2 mean up to 8 bits: 128 / 255 at level 2, everywhere
        // (measured: mean 0.5020, std below 0.00005 for every kernel and path).
        EXPECT_NEAR(mip.mean, 128.0 / 255, 0.0005);
        EXPECT_LT(mip.stddev, 0.001);
        // Without levels the kernels read single squares: measured std 0.168
        // (bilinear) to 0.251 (Lanczos-3) for 1-px squares, 0.33 to 0.37 for 2-px.
        EXPECT_GT(none.stddev, 0.15);
      }
    }
  }
}

TEST(Minification, FootprintsOfAtMostOnePixelGiveTheSameBytesAsNone) {
  const test_support::TempDir dir;
  const calib::Sequence sequence = CheckerSequence(dir.path(), 1);
  // (scale, supersampling): 1.3 and 1 magnify; 0.8 with 2 x 2 samples spans
  // 1.25 / 2 source pixels per sample.
  for (const auto& [scale, samples] : {std::pair{1.3, 1}, std::pair{1.0, 1}, std::pair{0.8, 2}}) {
    const mosaic::RayMesh mesh = PlacedMesh(sequence, scale);
    for (bool copy : {true, false}) {
      for (scene::Interpolation kernel :
           {scene::Interpolation::kBilinear, scene::Interpolation::kBicubic,
            scene::Interpolation::kLanczos3}) {
        SCOPED_TRACE(std::string(copy ? "copy path" : "light field") + ", " +
                     std::string(ToString(kernel)) + ", scale " + std::to_string(scale));
        const Rendered mip =
            RenderField(sequence, mesh, scene::Minification::kMip, copy, kernel, samples);
        const Rendered none =
            RenderField(sequence, mesh, scene::Minification::kNone, copy, kernel, samples);
        EXPECT_GT(mip.opaque, 1000);
        EXPECT_TRUE(SameBytes(mip.result.rgba, none.result.rgba));
      }
    }
  }
  // The same 0.8 with one sample per pixel spans 1.25 source pixels: filtered.
  const mosaic::RayMesh mesh = PlacedMesh(sequence, 0.8);
  for (bool copy : {true, false}) {
    const Rendered mip = RenderField(sequence, mesh, scene::Minification::kMip, copy);
    const Rendered none = RenderField(sequence, mesh, scene::Minification::kNone, copy);
    EXPECT_FALSE(SameBytes(mip.result.rgba, none.result.rgba)) << copy;
    EXPECT_LT(mip.stddev, none.stddev) << copy;
  }
}

TEST(Minification, BytesDoNotDependOnThreadsOrTiles) {
  const test_support::TempDir dir;
  const calib::Sequence sequence = CheckerSequence(dir.path(), 1);
  const mosaic::RayMesh mesh = PlacedMesh(sequence, 0.3);
  for (bool copy : {true, false}) {
    for (int samples : {1, 2}) {
      SCOPED_TRACE(std::string(copy ? "copy path" : "light field") + ", samples " +
                   std::to_string(samples));
      Rendered one, two, small_tiles;
      tbb::task_arena(1).execute([&] {
        one = RenderField(sequence, mesh, scene::Minification::kMip, copy,
                          scene::Interpolation::kBilinear, samples);
      });
      tbb::task_arena(2).execute([&] {
        two = RenderField(sequence, mesh, scene::Minification::kMip, copy,
                          scene::Interpolation::kBilinear, samples);
        small_tiles = RenderField(sequence, mesh, scene::Minification::kMip, copy,
                                  scene::Interpolation::kBilinear, samples, 16);
      });
      EXPECT_GT(one.opaque, 1000);
      EXPECT_TRUE(SameBytes(one.result.rgba, two.result.rgba));
      EXPECT_TRUE(SameBytes(one.result.rgba, small_tiles.result.rgba));
    }
  }
}

}  // namespace
}  // namespace rayspace::lightfield

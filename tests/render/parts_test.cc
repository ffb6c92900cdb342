// Part files and their merge (render/parts.h): bands cover the image exactly
// once, parts merged in any order give the bytes of the whole render for PNG,
// TIFF and EXR, and every kind of bad set of parts is one InputError with
// nothing written.
#include "render/parts.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "base/error.h"
#include "mosaic/layout.h"
#include "render/tiler.h"
#include "tests/mosaic/test_doubles.h"

namespace rayspace::render {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("rayspace_parts_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Two nadir views over the textured ground: the second rotated, scaled and
// cropped so that it blends with the first (ray path), leaving a corner
// uncovered; 101 rows, a prime, so that bands have unequal sizes.
struct Scene {
  calib::Sequence sequence =
      mosaic::testing::MakeSequence({mosaic::testing::NadirCamera({2, -1, 20}, 64, 48, 40),
                                     mosaic::testing::NadirCamera({8, -3, 20}, 64, 48, 40)});
  mosaic::testing::GroundPlane ground;
  mosaic::testing::ImageViews views{ground, sequence};
  mosaic::RayMesh mesh;
  Scene() {
    mosaic::Layout layout;
    layout.where = "parts.json";
    layout.width = 120;
    layout.height = 101;
    layout.cell_px = 6;
    mosaic::FragmentSpec first;
    first.kind = mosaic::FragmentKind::kView;
    first.view = "0000";
    first.output_from_fragment = mosaic::MakePlacement({0, 20}, 0, {1.2, 1.2});
    mosaic::FragmentSpec second = first;
    second.view = "0001";
    second.crop = {{2, 1}, {62, 3}, {61, 46}, {1, 44}};
    second.output_from_fragment = mosaic::MakePlacement({52, 4}, 8, {1.1, 1.0});
    layout.fragments = {first, second};
    mesh = mosaic::BuildMesh(layout, sequence);
  }
};

PartInfo Info(int k, int n, const std::string& source = "src", const std::string& settings = "{}") {
  return {{k, n}, source, settings};
}

// Renders part k/n of the scene into `file`.
void RenderPart(const Scene& scene, const PartInfo& info, const fs::path& file) {
  RenderOptions options;
  options.quiet = true;
  options.supersampling = 2;
  options.strip_rows = 9;
  RenderFiles files;
  files.image = file;
  files.image_type = io::PixelType::kFloat;
  files.band = PartBand(info, scene.mesh.height);
  RenderToFiles(scene.mesh, scene.ground, &scene.views, options, files);
}

TEST(Parts, ParseAndRanges) {
  EXPECT_EQ(ParsePart("2/5").index, 2);
  EXPECT_EQ(ParsePart("2/5").count, 5);
  EXPECT_EQ(ToString(ParsePart("1/1")), "1/1");
  for (const char* bad : {"0/3", "4/3", "3", "a/b", "1/0", "-1/3", "1/3x", "/3", "1/", ""}) {
    EXPECT_THROW(ParsePart(bad), InputError) << bad;
  }
  for (int total : {1, 7, 101, 4096}) {
    for (int n = 1; n <= std::min(total, 13); ++n) {
      int next = 0;
      for (int k = 1; k <= n; ++k) {
        const Range range = PartRange({k, n}, total);
        EXPECT_EQ(range.begin, next) << k << "/" << n << " of " << total;
        EXPECT_GT(range.end, range.begin);
        next = range.end;
      }
      EXPECT_EQ(next, total);
    }
  }
  EXPECT_THROW(PartBand(Info(1, 102), 101), InputError);
}

TEST(Parts, MergedPartsEqualTheWholeRender) {
  const Scene scene;
  const fs::path dir = TempDir("equal");
  RenderOptions options;
  options.quiet = true;
  options.supersampling = 2;
  for (const std::string name : {"whole.png", "whole.tif", "whole.exr"}) {
    RenderToFiles(scene.mesh, scene.ground, &scene.views, options, {.image = dir / name});
  }
  for (int n : {1, 3, 4}) {
    std::vector<fs::path> parts;
    for (int k = n; k >= 1; --k) {  // merge takes them in any order
      parts.push_back(dir / ("part" + std::to_string(k) + ".exr"));
      RenderPart(scene, Info(k, n), parts.back());
      const PartHeader header = ReadPartHeader(parts.back());
      EXPECT_EQ(header.info.part.index, k);
      EXPECT_EQ(header.full_height, 101);
      EXPECT_EQ(header.width, 120);
      EXPECT_EQ(header.rows.begin, PartRange({k, n}, 101).begin);
    }
    for (const std::string ext : {".png", ".tif", ".exr"}) {
      const fs::path merged = dir / ("merged" + std::to_string(n) + ext);
      MergeOptions merge;
      merge.quiet = true;
      merge.strip_rows = 5;
      const PartHeader result = MergeParts(parts, merged, merge);
      EXPECT_EQ(result.info.part.count, n);
      EXPECT_EQ(Bytes(merged), Bytes(dir / ("whole" + ext))) << n << " parts, " << ext;
    }
  }
  // 16-bit PNG and float EXR too.
  RenderToFiles(scene.mesh, scene.ground, &scene.views, options,
                {.image = dir / "whole16.png", .image_type = io::PixelType::kUint16});
  // (the parts of the last round, 4 of them)
  std::vector<fs::path> parts = {dir / "part2.exr", dir / "part4.exr", dir / "part1.exr",
                                 dir / "part3.exr"};
  MergeOptions merge;
  merge.quiet = true;
  merge.pixel_type = io::PixelType::kUint16;
  MergeParts(parts, dir / "merged16.png", merge);
  EXPECT_EQ(Bytes(dir / "merged16.png"), Bytes(dir / "whole16.png"));
  fs::remove_all(dir);
}

TEST(Parts, BadSetsOfPartsAreInputErrorsAndWriteNothing) {
  const Scene scene;
  const fs::path dir = TempDir("bad");
  for (int k = 1; k <= 3; ++k)
    RenderPart(scene, Info(k, 3), dir / ("p" + std::to_string(k) + ".exr"));
  RenderPart(scene, Info(2, 3, "other"), dir / "other_source.exr");
  RenderPart(scene, Info(2, 3, "src", R"({"samples":3})"), dir / "other_settings.exr");
  RenderPart(scene, Info(2, 4), dir / "of_four.exr");
  RenderOptions options;
  options.quiet = true;
  RenderToFiles(scene.mesh, scene.ground, &scene.views, options, {.image = dir / "plain.exr"});
  {  // a part cut short, as by a full disk or a killed copy
    const std::string bytes = Bytes(dir / "p3.exr");
    std::ofstream(dir / "cut.exr", std::ios::binary) << bytes.substr(0, bytes.size() * 2 / 3);
  }
  const fs::path p1 = dir / "p1.exr", p2 = dir / "p2.exr", p3 = dir / "p3.exr";
  const fs::path out = dir / "out.png";
  std::ofstream(dir / "existing.png") << "keep me";
  MergeOptions merge;
  merge.quiet = true;
  struct Case {
    std::vector<fs::path> parts;
    std::string expected;  // part of the message
  };
  const std::vector<Case> cases = {
      {{p1, p3}, "part 2/3 is missing"},
      {{p1, p2, p2, p3}, "again"},
      {{p1, dir / "other_source.exr", p3}, "other inputs"},
      {{p1, dir / "other_settings.exr", p3}, "other settings"},
      {{p1, dir / "of_four.exr", p3}, "part 2/4"},
      {{p1, p2, dir / "plain.exr"}, "rayspace:part: missing"},
      {{p1, p2, dir / "nonexistent.exr"}, "no such file"},
      {{p1, p2, dir / "cut.exr"}, "cut.exr"},
      {{}, "no part files"},
  };
  for (const Case& c : cases) {
    for (const fs::path& target : {out, dir / "existing.png"}) {
      try {
        MergeParts(c.parts, target, merge);
        ADD_FAILURE() << "no error for " << c.expected;
      } catch (const InputError& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find(c.expected), std::string::npos) << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      }
    }
    EXPECT_FALSE(fs::exists(out)) << c.expected;
    EXPECT_EQ(Bytes(dir / "existing.png"), "keep me") << c.expected;
  }
  EXPECT_THROW(MergeParts({p1, p2, p3}, p1, merge), InputError);  // -o is a part
  EXPECT_THROW(MergeParts({p1, p2, p3}, dir / "out.jpg", merge), InputError);
  // No temporary files left behind.
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_NE(entry.path().filename().string()[0], '.') << entry.path();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rayspace::render

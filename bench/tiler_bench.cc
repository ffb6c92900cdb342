// Tiler throughput (output megapixels per second) next to cv::remap on the same
// output size in the same run: the copy path (a warp of one source view) and
// light-field lookups with 1, 2 and 4 blended views (plane and depth-map proxy),
// bilinear; BM_TilerKernel: bicubic and Lanczos-3 on the copy path and the plane;
// BM_TilerMinified: the copy path with the view zoomed out 4x (its 160x120 output
// pixels each span 4x4 source pixels) through the view's mip levels and without;
// BM_TilerThreads: the speed-up of 2 threads over 1 on the same render
// (threads_2_speedup = time with 1 thread / time with 2).
// Counters: MPix_per_s (this benchmark), remap_MPix_per_s (cv::remap INTER_LINEAR
// of an 8-bit RGB image with float maps, measured at start-up: the median of 11
// batches of 10),
// ratio_to_remap = MPix_per_s / remap_MPix_per_s (1 = remap's speed).
//
// The fixture synthesises a small nadir flight over the city (5 views of
// 640x480, supersampling 1) into a temporary folder once.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "calib/path.h"
#include "io/image_io.h"
#include "lightfield/light_field.h"
#include "mosaic/layout.h"
#include "mosaic/ray_mesh.h"
#include "render/tiler.h"
#include "scene/scene.h"
#include "scene/synth.h"

namespace rayspace::render {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 640, kHeight = 480;
constexpr int kMinifiedWidth = kWidth / 4, kMinifiedHeight = kHeight / 4;

struct Fixture {
  fs::path dir;
  calib::Sequence sequence;
  mosaic::RayMesh copy_mesh;      // one source view, identity placement: all copy path
  mosaic::RayMesh minified_mesh;  // the same view zoomed out 4x: kMinifiedWidth x kMinifiedHeight
  // cv::remap's input: the same view with the same sub-pixel shift.
  cv::Mat remap_image, map_x, map_y;
  double remap_mpix_per_s = 0;

  Fixture() {
    dir = fs::temp_directory_path() / ("rayspace_tiler_bench_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const auto city = scene::MakeBuiltinScene("city", 1);
    calib::FlightPathOptions path;
    path.from = {-10, 0};
    path.to = {10, 0};
    path.altitude = 80;
    path.frame_count = 5;
    path.heading_offset_deg = 90;
    path.image.width = kWidth;
    path.image.height = kHeight;
    calib::Sequence seq;
    seq.kind = calib::SequenceKind::kFlightPath;
    seq.metadata = {{"scene", "city"}, {"seed", 1u}};
    scene::SynthOutputOptions output;
    output.directory = dir;
    output.supersampling = 1;
    output.quiet = true;
    sequence = scene::WriteSyntheticSequence(*city, calib::GenerateFlightPath(path), seq, output);

    mosaic::Layout layout;
    layout.sequence = dir / "views.json";
    layout.width = kWidth;
    layout.height = kHeight;
    layout.cell_px = 16;
    mosaic::FragmentSpec fragment;
    fragment.kind = mosaic::FragmentKind::kView;
    fragment.view = sequence.views[2].id;
    // A sub-pixel shift so that the copy path truly interpolates, like remap.
    fragment.output_from_fragment = mosaic::MakePlacement(Eigen::Vector2d(0.37, 0.21));
    fragment.crop = {
        {-0.5, -0.5}, {kWidth - 0.5, -0.5}, {kWidth - 0.5, kHeight - 0.5}, {-0.5, kHeight - 0.5}};
    layout.fragments.push_back(fragment);
    copy_mesh = mosaic::BuildMesh(layout, sequence);
    layout.width = kMinifiedWidth;
    layout.height = kMinifiedHeight;
    layout.fragments[0].output_from_fragment =
        mosaic::MakePlacement(Eigen::Vector2d(0.37, 0.21), 0, Eigen::Vector2d(0.25, 0.25));
    minified_mesh = mosaic::BuildMesh(layout, sequence);

    remap_image = io::ReadImage(sequence.views[2].image, io::PixelType::kUint8);
    map_x.create(kHeight, kWidth, CV_32FC1);
    map_y.create(kHeight, kWidth, CV_32FC1);
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        map_x.at<float>(y, x) = static_cast<float>(x - 0.37);
        map_y.at<float>(y, x) = static_cast<float>(y - 0.21);
      }
    }
    cv::Mat out;
    cv::remap(remap_image, out, map_x, map_y, cv::INTER_LINEAR);  // warm-up
    // The median rate of several batches: one batch on a shared machine can
    // land in another process's burst.
    constexpr int kBatches = 11, kRepeats = 10;
    std::vector<double> rates;
    for (int batch = 0; batch < kBatches; ++batch) {
      const auto start = std::chrono::steady_clock::now();
      for (int i = 0; i < kRepeats; ++i)
        cv::remap(remap_image, out, map_x, map_y, cv::INTER_LINEAR);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      rates.push_back(kRepeats * kWidth * kHeight / seconds / 1e6);
    }
    std::nth_element(rates.begin(), rates.begin() + kBatches / 2, rates.end());
    remap_mpix_per_s = rates[kBatches / 2];
  }
  ~Fixture() { fs::remove_all(dir); }
};

Fixture& GetFixture() {
  static Fixture fixture;
  return fixture;
}

void SetCounters(benchmark::State& state, int64_t pixels_per_iteration) {
  const Fixture& f = GetFixture();
  state.counters["MPix_per_s"] = benchmark::Counter(static_cast<double>(pixels_per_iteration) / 1e6,
                                                    benchmark::Counter::kIsIterationInvariantRate);
  state.counters["remap_MPix_per_s"] = f.remap_mpix_per_s;
}

// ratio_to_remap needs the measured rate: computed from the state's timing.
void FinishRatio(benchmark::State& state, int64_t pixels, double seconds) {
  const double rate = pixels / seconds / 1e6;
  state.counters["ratio_to_remap"] = rate / GetFixture().remap_mpix_per_s;
}

void BM_Remap(benchmark::State& state) {
  const Fixture& f = GetFixture();
  cv::Mat out;
  double seconds = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    cv::remap(f.remap_image, out, f.map_x, f.map_y, cv::INTER_LINEAR);
    benchmark::DoNotOptimize(out.data);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  SetCounters(state, kWidth * kHeight);
  FinishRatio(state, kWidth * kHeight * state.iterations(), seconds);
}
BENCHMARK(BM_Remap)->Unit(benchmark::kMillisecond)->UseRealTime();

// mode: 0 copy path, 1 light field with the plane proxy, 2 with depth maps.
const char* ModeLabel(int mode) {
  return mode == 0 ? "copy path" : mode == 1 ? "light field, plane" : "light field, depth maps";
}

// One render of the fixture's mesh per iteration with `kernel` for every source lookup.
void RunTiler(benchmark::State& state, int mode, int views, scene::Interpolation kernel) {
  const Fixture& f = GetFixture();
  lightfield::LightFieldOptions options;
  options.views = views;
  options.proxy = mode == 2 ? lightfield::DepthProxy::kDepthMaps : lightfield::DepthProxy::kPlane;
  options.interpolation = kernel;
  const lightfield::LightField field(f.sequence, options);
  RenderOptions render;
  render.quiet = true;
  render.use_copy_path = mode == 0;
  const ViewSampler* sampler = mode == 0 ? &field : nullptr;
  (void)Render(f.copy_mesh, field, sampler, render);  // warm the image cache
  double seconds = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const RenderResult result = Render(f.copy_mesh, field, sampler, render);
    benchmark::DoNotOptimize(result.rgba.data);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  SetCounters(state, kWidth * kHeight);
  FinishRatio(state, kWidth * kHeight * state.iterations(), seconds);
}

// Bilinear lookups (the default).
void BM_Tiler(benchmark::State& state) {
  const int mode = static_cast<int>(state.range(0));
  RunTiler(state, mode, static_cast<int>(state.range(1)), scene::Interpolation::kBilinear);
  state.SetLabel(ModeLabel(mode));
}
BENCHMARK(BM_Tiler)
    ->ArgNames({"mode", "views"})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({1, 4})
    ->Args({2, 1})
    ->Args({2, 2})
    ->Args({2, 4})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The other kernels (kernel: 1 bicubic, 2 Lanczos-3) on the copy path and the
// plane proxy; labels "copy path, bicubic" etc. (BM_Tiler has bilinear).
void BM_TilerKernel(benchmark::State& state) {
  const int mode = static_cast<int>(state.range(0));
  const scene::Interpolation kernel =
      state.range(2) == 1 ? scene::Interpolation::kBicubic : scene::Interpolation::kLanczos3;
  RunTiler(state, mode, static_cast<int>(state.range(1)), kernel);
  state.SetLabel(std::string(ModeLabel(mode)) + ", " + std::string(ToString(kernel)));
}
BENCHMARK(BM_TilerKernel)
    ->ArgNames({"mode", "views", "kernel"})
    ->Args({0, 1, 1})
    ->Args({0, 1, 2})
    ->Args({1, 1, 1})
    ->Args({1, 1, 2})
    ->Args({1, 2, 1})
    ->Args({1, 2, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The copy path zoomed out 4x (mip: 1 the view's mip levels, 0 none); labels
// "copy path, minified 4x, mip" and "..., none". The levels are built by the
// warm-up render (once per view), not timed.
void BM_TilerMinified(benchmark::State& state) {
  const Fixture& f = GetFixture();
  const bool mip = state.range(0) == 1;
  lightfield::LightFieldOptions options;
  options.views = 1;
  options.minification = mip ? scene::Minification::kMip : scene::Minification::kNone;
  const lightfield::LightField field(f.sequence, options);
  RenderOptions render;
  render.quiet = true;
  (void)Render(f.minified_mesh, field, &field, render);  // warm the image cache and levels
  double seconds = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const RenderResult result = Render(f.minified_mesh, field, &field, render);
    benchmark::DoNotOptimize(result.rgba.data);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  constexpr int64_t kPixels = int64_t{kMinifiedWidth} * kMinifiedHeight;
  SetCounters(state, kPixels);
  FinishRatio(state, kPixels * state.iterations(), seconds);
  state.SetLabel(mip ? "copy path, minified 4x, mip" : "copy path, minified 4x, none");
}
BENCHMARK(BM_TilerMinified)
    ->ArgNames({"mip"})
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same renders in a 1-thread and a 2-thread arena, alternately.
void BM_TilerThreads(benchmark::State& state) {
  const Fixture& f = GetFixture();
  const int mode = static_cast<int>(state.range(0));
  lightfield::LightFieldOptions options;
  options.views = static_cast<int>(state.range(1));
  options.proxy = mode == 2 ? lightfield::DepthProxy::kDepthMaps : lightfield::DepthProxy::kPlane;
  const lightfield::LightField field(f.sequence, options);
  RenderOptions render;
  render.quiet = true;
  render.use_copy_path = mode == 0;
  const ViewSampler* sampler = mode == 0 ? &field : nullptr;
  (void)Render(f.copy_mesh, field, sampler, render);  // warm the image cache
  tbb::task_arena one(1), two(2);
  double seconds[2] = {0, 0};
  for (auto _ : state) {
    for (int arena = 0; arena < 2; ++arena) {
      const auto start = std::chrono::steady_clock::now();
      RenderResult result;
      (arena == 0 ? one : two).execute([&] {
        result = Render(f.copy_mesh, field, sampler, render);
      });
      benchmark::DoNotOptimize(result.rgba.data);
      seconds[arena] +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
  }
  state.counters["threads_2_speedup"] = seconds[0] / seconds[1];
  state.SetLabel(ModeLabel(mode));
}
BENCHMARK(BM_TilerThreads)
    ->ArgNames({"mode", "views"})
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace rayspace::render

BENCHMARK_MAIN();

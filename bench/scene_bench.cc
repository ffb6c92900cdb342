// Primary rays per second on the built-in city, 1024x768 pinhole views from the
// recommended flight (calib::GenerateFlightPath defaults: 80 m altitude along
// y = 0), with 1 and 2 threads.
//
//   build/bench/scene_bench --benchmark_counter_table=true
//
// Counters: rays/s (items_per_second). "RenderView" includes camera ray
// generation (calib::PixelToRay), Embree traversal, double-precision hit
// refinement, texturing and the image write; "Sample" traces precomputed rays
// only (SampleParallel, batches of 256).
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <vector>

#include "calib/path.h"
#include "scene/render_view.h"
#include "scene/scene.h"

namespace rayspace::scene {
namespace {

const Scene& City() {
  static const std::unique_ptr<Scene> city = MakeBuiltinScene("city", 1);
  return *city;
}

// The middle frame of the default flight, nadir (pitch 90) or oblique (pitch 45).
calib::Camera FlightCamera(double pitch_deg) {
  calib::FlightPathOptions options;
  options.frame_count = 5;
  options.pitch_deg = pitch_deg;
  options.image.width = 1024;
  options.image.height = 768;
  options.image.horizontal_fov_deg = 60;
  return calib::GenerateFlightPath(options)[2];
}

void BM_RenderViewCity(benchmark::State& state) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<size_t>(state.range(0)));
  const calib::Camera camera = FlightCamera(static_cast<double>(state.range(1)));
  const ViewRenderOptions options{static_cast<int>(state.range(2))};
  for (auto _ : state) {
    ViewRender render = RenderView(City(), camera, options);
    benchmark::DoNotOptimize(render.rgb.data);
  }
  const int64_t rays =
      int64_t{camera.width} * camera.height * options.supersampling * options.supersampling;
  state.SetItemsProcessed(state.iterations() * rays);
  state.counters["Mrays/s"] = benchmark::Counter(static_cast<double>(rays) * 1e-6,
                                                 benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RenderViewCity)
    ->ArgNames({"threads", "pitch", "ss"})
    ->Args({1, 90, 1})
    ->Args({2, 90, 1})
    ->Args({1, 45, 1})
    ->Args({2, 45, 1})
    ->Args({2, 90, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_SampleCity(benchmark::State& state) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<size_t>(state.range(0)));
  const calib::Camera camera = FlightCamera(static_cast<double>(state.range(1)));
  std::vector<glc::Ray> rays;
  rays.reserve(static_cast<size_t>(camera.width) * camera.height);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) rays.push_back(calib::PixelToRay(camera, {x, y}));
  }
  std::vector<RaySample> out(rays.size());
  for (auto _ : state) {
    SampleParallel(City(), rays, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(rays.size()));
  state.counters["Mrays/s"] = benchmark::Counter(static_cast<double>(rays.size()) * 1e-6,
                                                 benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SampleCity)
    ->ArgNames({"threads", "pitch"})
    ->Args({1, 90})
    ->Args({2, 90})
    ->Args({1, 45})
    ->Args({2, 45})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace rayspace::scene

BENCHMARK_MAIN();

// Depth estimation throughput (views per second) and accuracy per knob setting,
// on a synthetic nadir city flight of 640x480 views (the demo's: 80 m altitude,
// 60 degree field of view, 5 m between views) whose ray-traced depth maps are the
// truth. Run it on 2 cores: `taskset -c 0,1 depth_bench`.
//
// Counters per setting: views_per_s, ratio_to_default (views_per_s over the
// default setting's, measured in the same run), coverage (share of surface pixels
// with an estimate), median_rel_err and p90_rel_err (|estimate - truth| / truth).
// "Knobs/..." run on the middle 9 views of the flight; "Flight31/default" is the
// whole 31-view flight at the default setting (the 60 s aim).
//
// The flight is rendered once into a temporary folder (supersampling 2), or read
// from RAYSPACE_DEPTH_BENCH_SEQUENCE (a views.json with depth maps) if set.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>

#include "calib/path.h"
#include "depth/accuracy.h"
#include "depth/estimate.h"
#include "io/image_io.h"
#include "scene/scene.h"
#include "scene/synth.h"

namespace rayspace::depth {
namespace {

namespace fs = std::filesystem;

struct Fixture {
  fs::path dir;
  calib::Sequence sequence;
  std::vector<cv::Mat> truth;

  Fixture() {
    if (const char* given = std::getenv("RAYSPACE_DEPTH_BENCH_SEQUENCE")) {
      sequence = calib::LoadSequence(given);
    } else {
      dir = fs::temp_directory_path() / ("rayspace_depth_bench_" + std::to_string(::getpid()));
      fs::remove_all(dir);
      calib::FlightPathOptions path;
      path.from = {-75, 0};
      path.to = {75, 0};
      path.altitude = 80;
      path.frame_count = 31;
      path.pitch_deg = 90;
      path.heading_offset_deg = 90;
      path.image.width = 640;
      path.image.height = 480;
      path.image.horizontal_fov_deg = 60;
      calib::Sequence seq;
      seq.kind = calib::SequenceKind::kFlightPath;
      scene::SynthOutputOptions output;
      output.directory = dir;
      output.supersampling = 2;
      output.quiet = true;
      const auto city = scene::MakeBuiltinScene("city", 1);
      sequence = scene::WriteSyntheticSequence(*city, calib::GenerateFlightPath(path), seq, output);
    }
    for (calib::View& view : sequence.views) {
      truth.push_back(io::ReadImage(view.depth.value(), io::PixelType::kFloat));
      view.depth.reset();  // withheld
    }
  }
  ~Fixture() {
    std::error_code ignored;
    if (!dir.empty()) fs::remove_all(dir, ignored);
  }
};

Fixture& GetFixture() {
  static Fixture fixture;
  return fixture;
}

std::map<std::string, double>& ViewsPerSecond() {
  static std::map<std::string, double> rates;
  return rates;
}

void Run(benchmark::State& state, const std::string& name, DepthOptions options, int views) {
  Fixture& f = GetFixture();
  options.quiet = true;
  calib::Sequence sequence = f.sequence;
  const int total = static_cast<int>(sequence.views.size());
  const int first = std::max(0, (total - views) / 2);
  sequence.views.assign(f.sequence.views.begin() + first,
                        f.sequence.views.begin() + std::min(total, first + views));
  DepthEstimate estimate;
  double seconds = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    estimate = EstimateDepth(sequence, options);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  DepthAccuracyMeter meter;
  for (size_t i = 0; i < estimate.views.size(); ++i) {
    meter.Add(estimate.views[i].depth, f.truth[first + i]);
  }
  const DepthAccuracy a = meter.Summary();
  const double rate = static_cast<double>(sequence.views.size()) * state.iterations() / seconds;
  ViewsPerSecond()[name] = rate;
  state.counters["views_per_s"] = rate;
  state.counters["coverage"] = a.coverage;
  state.counters["median_rel_err"] = a.median_relative_error;
  state.counters["p90_rel_err"] = a.p90_relative_error;
  const auto base = ViewsPerSecond().find("default");
  if (base != ViewsPerSecond().end()) state.counters["ratio_to_default"] = rate / base->second;
}

void Register() {
  struct Setting {
    std::string name;
    DepthOptions options;
  };
  std::vector<Setting> settings;
  settings.push_back({"default", {}});
  const auto with = [&](const std::string& name, auto change) {
    DepthOptions o;
    change(o);
    settings.push_back({name, o});
  };
  with("scale_0.5", [](DepthOptions& o) { o.scale = 0.5; });
  with("hypotheses_64", [](DepthOptions& o) { o.hypotheses = 64; });
  with("hypotheses_256", [](DepthOptions& o) { o.hypotheses = 256; });
  with("window_5", [](DepthOptions& o) { o.window = 5; });
  with("window_11", [](DepthOptions& o) { o.window = 11; });
  with("neighbours_2", [](DepthOptions& o) { o.neighbours = 2; });
  with("neighbours_6", [](DepthOptions& o) { o.neighbours = 6; });
  with("consistency_0.02", [](DepthOptions& o) { o.consistency = 0.02; });
  for (const Setting& s : settings) {
    benchmark::RegisterBenchmark(("Knobs/" + s.name).c_str(),
                                 [s](benchmark::State& state) { Run(state, s.name, s.options, 9); })
        ->Iterations(1)
        ->Unit(benchmark::kSecond);
  }
  benchmark::RegisterBenchmark("Flight31/default",
                               [](benchmark::State& state) { Run(state, "flight31", {}, 31); })
      ->Iterations(1)
      ->Unit(benchmark::kSecond);
}

}  // namespace
}  // namespace rayspace::depth

int main(int argc, char** argv) {
  rayspace::depth::Register();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

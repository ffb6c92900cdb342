// Throughput of the GLC core: Classify (mosaic classifies every triangle of a
// render) and Project. Run: build/bench/glc_bench
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "glc/classify.h"
#include "glc/project.h"

namespace {

using rayspace::glc::Glc;

// Random generator triples: general GLCs (xslit / bilinear) and exact pinholes.
std::vector<Glc> MakeGlcs(size_t count, bool pinholes) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Glc> glcs(count);
  for (Glc& glc : glcs) {
    const Eigen::Vector2d centre(unit(rng), unit(rng));
    for (auto& r : glc.rays) {
      const Eigen::Vector2d uv(unit(rng), unit(rng));
      const Eigen::Vector2d st = pinholes ? Eigen::Vector2d(centre + 0.5 * (uv - centre))
                                          : Eigen::Vector2d(unit(rng), unit(rng));
      r << st, uv;
    }
  }
  return glcs;
}

void BM_Classify(benchmark::State& state) {
  const std::vector<Glc> glcs = MakeGlcs(4096, state.range(0) == 1);
  size_t i = 0;
  for (auto _ : state) {
    auto c = rayspace::glc::TryClassify(glcs[i++ & 4095]);
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(state.range(0) == 1 ? "pinholes" : "general");
}
BENCHMARK(BM_Classify)->Arg(0)->Arg(1);

void BM_Project(benchmark::State& state) {
  const std::vector<Glc> glcs = MakeGlcs(64, false);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Eigen::Vector3d> points(4096);
  for (auto& p : points) p = Eigen::Vector3d(unit(rng), unit(rng), 3 * unit(rng));
  size_t i = 0;
  for (auto _ : state) {
    auto p = rayspace::glc::Project(glcs[i & 63], points[i & 4095]);
    ++i;
    benchmark::DoNotOptimize(p);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Project);

}  // namespace

BENCHMARK_MAIN();

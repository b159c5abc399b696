// Google Benchmark of the CPU reference: neighbour search, one neighbour-loop pass and a whole
// fluid step on a dam-break block, reported as particles per second.

#include <benchmark/benchmark.h>

#include <nlohmann/json.hpp>

#include "backend_cpu/cpu_backend.hpp"
#include "core/pipeline.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"

namespace {

struct Fixture {
  pec::Scene scene;
  pec::ParticleState state;
  explicit Fixture(double spacing) {
    auto j = nlohmann::json::parse(*pec::builtin_scene_text("dam_break"));
    j["spacing"] = spacing;
    scene = pec::load_scene(j, "bench");
    state = pec::build_particles(scene);
  }
};

double spacing_for(int64_t arg) { return 0.02 / std::cbrt(double(arg) / 8.0); }

void BM_BuildNeighbors(benchmark::State& st) {
  Fixture f(spacing_for(st.range(0)));
  pec::cpu::CpuBackend<float> b;
  b.upload(f.state, pec::SimParams::from_scene(f.scene));
  for (auto _ : st) b.build_neighbors();
  st.counters["particles"] = double(f.state.size());
  st.SetItemsProcessed(st.iterations() * int64_t(f.state.size()));
}

void BM_ComputeDensity(benchmark::State& st) {
  Fixture f(spacing_for(st.range(0)));
  pec::cpu::CpuBackend<float> b;
  b.upload(f.state, pec::SimParams::from_scene(f.scene));
  b.build_neighbors();
  for (auto _ : st) b.compute_density();
  st.SetItemsProcessed(st.iterations() * int64_t(f.state.size()));
}

void BM_FluidStep(benchmark::State& st) {
  Fixture f(spacing_for(st.range(0)));
  pec::cpu::CpuBackend<float> b;
  b.upload(f.state, pec::SimParams::from_scene(f.scene));
  pec::Pipeline pipe(b, f.scene);
  double t = 0;
  for (auto _ : st) {
    pipe.step(t, 1e-3);
    t += 1e-3;
  }
  st.SetItemsProcessed(st.iterations() * int64_t(f.state.size()));
}

}  // namespace

// The argument scales the dam break's resolution: 8 is the built-in scene (~16K particles).
BENCHMARK(BM_BuildNeighbors)->Arg(8)->Arg(64)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ComputeDensity)->Arg(8)->Arg(64)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FluidStep)->Arg(8)->Arg(64)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();

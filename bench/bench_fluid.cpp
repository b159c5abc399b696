// Google Benchmark of every fluid pass and of the whole step, on each backend and precision
// this machine has (CUDA ones register only with a device), on the dam break at ~100K and
// ~1M particles. Reported as particles per second (items); solver passes run a fixed 5
// iterations so backends do the same work. bench/README.md says how to run it.

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "backend_cuda/device_query.hpp"
#include "core/pipeline.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"

namespace {

struct Setup {
  pec::Scene scene;
  pec::ParticleState state;
};

// The dam break at the spacing that gives about `target` particles (fluid + walls).
const Setup& setup(std::int64_t target) {
  static std::map<std::int64_t, Setup> cache;
  auto it = cache.find(target);
  if (it != cache.end()) return it->second;
  auto j = nlohmann::json::parse(*pec::builtin_scene_text("dam_break"));
  // 23172 particles at 2 cm; fluid grows as dx^-3, walls as dx^-2: solve on the fluid part.
  double dx = 0.02 * std::cbrt(23172.0 / double(target));
  for (int k = 0; k < 20; ++k) {
    const double n = 8100.0 * std::pow(0.02 / dx, 3) + 15072.0 * std::pow(0.02 / dx, 2);
    dx *= std::cbrt(n / double(target));
  }
  j["spacing"] = dx;
  j["solver"] = {{"min_iterations", 5}, {"max_iterations", 5}};
  Setup s;
  s.scene = pec::load_scene(j, "bench");
  s.state = pec::build_particles(s.scene);
  return cache.emplace(target, std::move(s)).first->second;
}

struct Target {
  std::string backend;
  pec::Precision precision;
};

// Runs pass `pass` of the pipeline (or the whole step for pass = -1) repeatedly, after one
// whole step so the state (densities, stiffness, neighbour lists) is the one of a run.
void run(benchmark::State& st, Target t, std::int64_t size, int pass) {
  const Setup& s = setup(size);
  std::unique_ptr<pec::Backend> b = pec::make_backend(t.backend, t.precision);
  b->upload(s.state, pec::SimParams::from_scene(s.scene));
  pec::Pipeline pipe(*b, s.scene);
  pipe.set_check_finite(false);
  const double dt = 1e-4;
  pipe.step(0.0, dt);
  double time = dt;
  pec::StepInfo info;
  for (auto _ : st) {
    if (pass < 0)
      pipe.step(time, dt);
    else
      pipe.run_pass(static_cast<std::size_t>(pass), time, dt, info);
    b->synchronize();
  }
  st.counters["particles"] = double(s.state.size());
  st.SetItemsProcessed(st.iterations() * std::int64_t(s.state.size()));
}

void register_all() {
  std::vector<Target> targets = {{"cpu", pec::Precision::Float}};
  if (pec::cuda::device_count() > 0) {
    targets.push_back({"cuda", pec::Precision::Float});
    targets.push_back({"cuda", pec::Precision::Double});
  }
  const pec::Scene& scene = setup(100000).scene;
  std::vector<std::string> passes;
  {
    // The pass names of a dam-break pipeline (the backend only has to exist).
    std::unique_ptr<pec::Backend> b = pec::make_backend("cpu", pec::Precision::Float);
    passes = pec::Pipeline(*b, scene).pass_names();
  }
  for (const Target& t : targets)
    for (const std::int64_t size : {100000, 1000000}) {
      const std::string tag = t.backend + "_" + pec::precision_name(t.precision) + "/" +
                              (size == 100000 ? "100K" : "1M");
      for (int k = -1; k < static_cast<int>(passes.size()); ++k) {
        const std::string name = (k < 0 ? std::string("step") : passes[k]) + "/" + tag;
        benchmark::RegisterBenchmark(name.c_str(), [t, size, k](benchmark::State& st) {
          run(st, t, size, k);
        })->Unit(benchmark::kMillisecond)->UseRealTime();
      }
    }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

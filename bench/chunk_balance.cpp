// How evenly a static OpenMP schedule would share a scene's fluid work among T threads: the
// CPU backend's particle order after its first neighbour build (cell-sorted), cut into T
// contiguous chunks of ceil(n / T) particles (libgomp's schedule(static) makes them differ by
// at most one particle instead: the same bound to 1e-3), each chunk's work counted as the
// neighbours of its fluid particles (what every solver pass loops over). The busiest chunk
// sets the step time, so mean / busiest bounds the parallel efficiency. A count, not a timing
// (docs/performance.md, "OpenMP strong scaling").
// Usage: pec_chunk_balance SCENE [--resolution R]

#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>

#include "backend_cpu/cpu_backend.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"

int main(int argc, char** argv) try {
  if (argc != 2 && !(argc == 4 && std::string(argv[2]) == "--resolution")) {
    std::fprintf(stderr, "usage: pec_chunk_balance SCENE [--resolution R]\n");
    return 2;
  }
  const pec::Scene scene = pec::resolve_scene(argv[1], argc == 4 ? std::stod(argv[3]) : 1.0);
  pec::cpu::CpuBackend<float> backend;
  backend.upload(pec::build_particles(scene), pec::SimParams::from_scene(scene));
  backend.build_neighbors();
  pec::ParticleState s;
  backend.download(s);
  const std::size_t n = s.size();
  if (s.count(pec::Kind::Fluid) == 0) {
    std::fprintf(stderr, "pec_chunk_balance: the scene has no fluid, so no fluid work to share\n");
    return 1;
  }
  std::printf("%zu particles\nthreads  busiest/mean  efficiency bound\n", n);
  for (const std::size_t threads : {1, 2, 4, 8, 16, 32}) {
    const std::size_t chunk = (n + threads - 1) / threads;
    double total = 0, busiest = 0;
    for (std::size_t begin = 0; begin < n; begin += chunk) {
      double work = 0;
      for (std::size_t i = begin; i < std::min(n, begin + chunk); ++i)
        if (s.kind[i] == static_cast<std::uint8_t>(pec::Kind::Fluid)) work += s.neighbor_count[i];
      total += work;
      busiest = std::max(busiest, work);
    }
    const double mean = total / static_cast<double>(threads);
    std::printf("%7zu  %12.3f  %16.3f\n", threads, busiest / mean, mean / busiest);
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "pec_chunk_balance: %s\n", e.what());
  return 1;
}

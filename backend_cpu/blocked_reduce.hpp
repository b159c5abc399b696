#pragma once
// Floating-point sums that do not depend on the thread count or on which thread finishes
// first: fixed blocks of particles, each summed in index order in parallel, then the block
// partials in block order. An OpenMP reduction(+) combines its threads' partials in arrival
// order, so the last bits of a sum (and through the solver's convergence test, an iteration
// count) could change from run to run, and a resumed run would not be bit-identical.

#include <cstdint>
#include <vector>

namespace pec::cpu {

// Acc: default-constructible, with merge(const Acc&) combining a later block into it.
// body(i, acc) adds particle i.
template <typename Acc, typename Body>
Acc blocked_reduce(std::int64_t n, Body&& body) {
  constexpr std::int64_t kBlock = 2048;
  const std::int64_t blocks = (n + kBlock - 1) / kBlock;
  std::vector<Acc> part(static_cast<std::size_t>(blocks));
#pragma omp parallel for schedule(dynamic, 1)  // a block is 2048 particles
  for (std::int64_t b = 0; b < blocks; ++b) {
    Acc a;
    const std::int64_t end = b * kBlock + kBlock < n ? b * kBlock + kBlock : n;
    for (std::int64_t i = b * kBlock; i < end; ++i) body(i, a);
    part[static_cast<std::size_t>(b)] = a;
  }
  Acc total;
  for (const Acc& a : part) total.merge(a);
  return total;
}

}  // namespace pec::cpu

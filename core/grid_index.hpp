#pragma once
// The uniform grid of cell size h over the scene's domain that both backends' neighbour
// searches use: the same cell for the same position, on the host and on the device.
// Positions outside the domain are clamped to its border cells: clamping never moves two
// particles within h of each other more than one cell apart, so the 27-cell search stays
// exact (only slower for particles far outside).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "core/math.hpp"

namespace pec {

// a * b and a + b never contracted into an FMA on the device, for tests that must decide
// alike on both backends: nvcc contracts a * b + c, the _rn intrinsics are never
// contracted, and the host compiles ISO C++ (-ffp-contract=off), so both round alike.
template <typename T>
PEC_HD inline T mul_rn(T a, T b) {
#if defined(__CUDA_ARCH__)
  if constexpr (sizeof(T) == sizeof(float))
    return __fmul_rn(a, b);
  else
    return __dmul_rn(a, b);
#else
  return a * b;
#endif
}

template <typename T>
PEC_HD inline T add_rn(T a, T b) {
#if defined(__CUDA_ARCH__)
  if constexpr (sizeof(T) == sizeof(float))
    return __fadd_rn(a, b);
  else
    return __dadd_rn(a, b);
#else
  return a + b;
#endif
}

template <typename T>
PEC_HD inline T dot_rn(const Vec3<T>& a, const Vec3<T>& b) {
  return add_rn(add_rn(mul_rn(a.x, b.x), mul_rn(a.y, b.y)), mul_rn(a.z, b.z));
}

// a + t b, rounded alike on both backends.
template <typename T>
PEC_HD inline Vec3<T> madd_rn(const Vec3<T>& a, T t, const Vec3<T>& b) {
  return Vec3<T>(add_rn(a.x, mul_rn(t, b.x)), add_rn(a.y, mul_rn(t, b.y)),
                 add_rn(a.z, mul_rn(t, b.z)));
}

// |a - b|^2 < h2, rounded alike on the host and the device: a contracted sum of squares
// would move a pair at distance ~h in or out of the neighbour list on one backend only.
template <typename T>
PEC_HD inline bool within_support(const Vec3<T>& a, const Vec3<T>& b, T h2) {
  const Vec3<T> d = a - b;
  return dot_rn(d, d) < h2;
}

struct GridIndex {
  double lo[3] = {0, 0, 0};
  double inv_cell = 1;
  int dims[3] = {1, 1, 1};
  int bits[3] = {0, 0, 0};  // of a cell coordinate along each axis (axis_bits), set by make

  // Throws std::runtime_error if the grid would need more than `max_cells` cells.
  static GridIndex make(const Vec3d& lo, const Vec3d& hi, double cell,
                        std::int64_t max_cells = 400'000'000) {
    GridIndex g;
    g.inv_cell = 1.0 / cell;
    std::int64_t total = 1;
    for (int k = 0; k < 3; ++k) {
      g.lo[k] = lo[k];
      g.dims[k] = std::max(1, static_cast<int>(std::ceil((hi[k] - lo[k]) * g.inv_cell)));
      total *= g.dims[k];
      g.bits[k] = g.axis_bits(k);
    }
    if (total > max_cells)
      throw std::runtime_error("the domain needs " + std::to_string(total) + " grid cells (limit " +
                               std::to_string(max_cells) +
                               "): shrink the domain or raise the spacing");
    return g;
  }

  PEC_HD std::int64_t cell_count() const {
    return static_cast<std::int64_t>(dims[0]) * dims[1] * dims[2];
  }

  // Computed in double for both precisions, so float and double runs bin alike.
  template <typename T>
  PEC_HD void coords(const Vec3<T>& p, int c[3]) const {
    for (int k = 0; k < 3; ++k) {
      const double f = std::floor((static_cast<double>(p[k]) - lo[k]) * inv_cell);
      const double top = static_cast<double>(dims[k] - 1);
      c[k] = static_cast<int>(!(f >= 0.0) ? 0.0 : (f > top ? top : f));  // NaN: cell 0
    }
  }

  PEC_HD std::int64_t linear(int cx, int cy, int cz) const {
    return (static_cast<std::int64_t>(cz) * dims[1] + cy) * dims[0] + cx;
  }

  template <typename T>
  PEC_HD std::int64_t cell_of(const Vec3<T>& p) const {
    int c[3];
    coords(p, c);
    return linear(c[0], c[1], c[2]);
  }

  // Bits of a cell coordinate along axis k (none for an axis one cell long).
  PEC_HD int axis_bits(int k) const {
    int b = 0;
    while ((std::int64_t(1) << b) < dims[k]) ++b;
    return b;
  }
  PEC_HD int curve_bits() const { return bits[0] + bits[1] + bits[2]; }

  // The cell's place on a Z-order (Morton) curve: the coordinates' bits interleaved, x
  // lowest, each axis while it has bits left. Cells near in space get near codes, so
  // particles stored in this order find their neighbours' data in the same cache lines more
  // often than in row order (linear), which is the order of the cell table.
  PEC_HD std::uint64_t curve_code(int cx, int cy, int cz) const {
    const int c[3] = {cx, cy, cz};
    std::uint64_t code = 0;
    int at = 0;
    for (int level = 0; level < bits[0] || level < bits[1] || level < bits[2]; ++level)
      for (int k = 0; k < 3; ++k)
        if (level < bits[k]) code |= static_cast<std::uint64_t>((c[k] >> level) & 1) << at++;
    return code;
  }
  template <typename T>
  PEC_HD std::uint64_t curve_code_of(const Vec3<T>& p) const {
    int c[3];
    coords(p, c);
    return curve_code(c[0], c[1], c[2]);
  }
  // The linear cell of a curve code.
  PEC_HD std::int64_t cell_of_curve_code(std::uint64_t code) const {
    int c[3] = {0, 0, 0}, at = 0;
    for (int level = 0; level < bits[0] || level < bits[1] || level < bits[2]; ++level)
      for (int k = 0; k < 3; ++k)
        if (level < bits[k]) c[k] |= static_cast<int>((code >> at++) & 1) << level;
    return linear(c[0], c[1], c[2]);
  }
};

}  // namespace pec

#pragma once
// Least-squares line fits shared by the cases.

#include <cmath>
#include <vector>

namespace pec::validation {

// Slope of the least-squares line of y against x; NaN with fewer than two distinct x.
inline double fit_slope(const std::vector<double>& x, const std::vector<double>& y) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
    n += 1;
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  const double d = n * sxx - sx * sx;
  return n >= 2 && d > 0 ? (n * sxy - sx * sy) / d : NAN;
}

}  // namespace pec::validation

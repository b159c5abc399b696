// The bounds that depend on the run's precision (validation/cases/cases.hpp says which).

#include <algorithm>
#include <cmath>

#include "validation/cases/cases.hpp"

namespace pec::validation {

double cross_limit(Precision p) { return p == Precision::Double ? 1e-10 : 1e-4; }

double roundoff_limit(Precision p, double double_bound, double steps) {
  const double u = p == Precision::Double ? 0x1p-53 : 0x1p-24;
  return std::max(double_bound, 16 * u * std::sqrt(std::max(steps, 1.0)));
}

}  // namespace pec::validation

// The porous solid's per-particle state (seed Sec. 4.1, 5.1): saturation gathered from the
// absorbed fluid (Eq. 23), pore pressure (Eq. 12), softening and swelling (Eq. 13, 14) and
// porosity (Eq. 16). Formulas: core/physics/porous.hpp; choices: docs/physics.md.

#include "core/physics/porous.hpp"

#include "backend_cpu/cpu_backend.hpp"
#include "core/kernels.hpp"

namespace pec::cpu {

// S_p,k = S^0_p,k + (1 / phi_p) sum_f S_f,k V_f W_pf: the pores' initial content plus the
// absorbed volume of phase k per unit volume around p, over the pore volume fraction (our
// reading of Eq. 23: a fraction of the pore volume, so that a full REV has S_p = 1 and
// more fluid raises p^D above p_0). Then p^D of Eq. (12).
template <typename Real>
void CpuBackend<Real>::pore_pressure() {
  const int np = phases_;
  const CubicSpline<Real> kern(h_);
  const bool lists = nb_offset_.size() == x_.size() + 1;
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t a = 0; a < ns; ++a) {
    const std::uint32_t p = solids_[a];
    if (!is_porous(p)) continue;
    const PorousTable& m = porous_table_[material_[p]];
    Real* sp = &sat_[std::size_t(p) * np];
    for (int k = 0; k < np; ++k) sp[k] = m.initial_saturation[k];
    if (lists)
      for_each_neighbor(p, [&](std::uint32_t f) {
        if (!is_fluid(f)) return;
        const Real w = volume_[f] * kern.W(norm(x_[p] - x_[f])) / porosity_[p];
        for (int k = 0; k < np; ++k) sp[k] += sat_[std::size_t(f) * np + k] * w;
      });
    Real total = 0;
    for (int k = 0; k < np; ++k) total += sp[k];
    pore_p_[p] = pec::pore_pressure(m.p0, total, dilation_[p], swell_[p], m.compressibility);
  }
}

template <typename Real>
void CpuBackend<Real>::pec_material() {
  const int np = phases_;
  const std::int64_t ns = static_cast<std::int64_t>(solids_.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t a = 0; a < ns; ++a) {
    const std::uint32_t p = solids_[a];
    if (!is_porous(p)) continue;
    const PorousTable& m = porous_table_[material_[p]];
    const Real* sp = &sat_[std::size_t(p) * np];
    soft_[p] = softening_factor(m.softening.data(), sp, np, m.min_stiffness);  // Eq. (13)
    swell_[p] = swelling_dilation(m.swelling.data(), sp, np);                  // Eq. (14)
    porosity_[p] = porosity(m.porosity0, m.change, pore_p_[p], m.p0);          // Eq. (16)
  }
}

template void CpuBackend<float>::pore_pressure();
template void CpuBackend<float>::pec_material();
template void CpuBackend<double>::pore_pressure();
template void CpuBackend<double>::pec_material();

}  // namespace pec::cpu

// `injection_energy` (issue 7, seed paper Fig. 14; the built-in scene `injection`): a
// nozzle injects water for 0.5 s into a
// high-permeability porous slab (held, k = 1e-7 m^2) that covers the floor of a tank; then
// the injection stops. The pore drag (Eq. 8) and the pressure solve must take out the
// energy brought in: the kinetic energy and the momentum settle to a small fraction of
// their peaks, and no particle leaves the tank.

#include <algorithm>
#include <cmath>
#include <set>

#include "core/pipeline.hpp"
#include "validation/cases/cases.hpp"

namespace pec::validation {

CaseResult run_injection_energy(const CaseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult r;
  r.name = "injection_energy";
  const double dx = case_spacing(opt, 0.01, 0.005), end = opt.quick ? 2.0 : 3.0;
  const double W = 0.2, H = 0.3, D = 0.1;  // the tank
  const nlohmann::json scene = builtin_case_scene("injection", dx, end, end / 60);
  double peak_ke = 0, final_ke = NAN, peak_p = 0, final_p = NAN, absorbed = 0;
  std::set<std::int64_t> escaped_ids;  // particles that were ever outside the tank
  double injected = 0;
  std::string stopped;
  r.details["energy_history"] = nlohmann::json::array();
  try {
    run_case_scene(scene, r.name, opt, [&](const ParticleState& s, const FrameInfo& f) {
      const double ke = f.red.kinetic_energy, p = norm(f.red.momentum);
      peak_ke = std::max(peak_ke, ke);
      peak_p = std::max(peak_p, p);
      final_ke = ke;
      final_p = p;
      absorbed = f.red.absorbed_volume;
      injected = 0;
      for (std::size_t i = 0; i < s.size(); ++i) {
        if (s.kind[i] == static_cast<std::uint8_t>(Kind::Fluid)) injected += s.rest_volume[i];
        if (s.kind[i] == static_cast<std::uint8_t>(Kind::Boundary)) continue;
        const Vec3d& x = s.x[i];
        if (x.x < -dx || x.x > W + dx || x.z < -dx || x.z > D + dx || x.y < -dx || x.y > H + dx)
          escaped_ids.insert(s.id[i]);
      }
      r.details["energy_history"].push_back(
          {{"t", f.time}, {"ke", ke}, {"momentum", p}, {"absorbed_volume", absorbed}});
    });
  } catch (const NonFiniteError& e) {
    stopped = e.what();
  }
  r.bound("non_finite", stopped.empty() ? 0.0 : 1.0, 0.5);
  r.bound("final_to_peak_kinetic_energy", peak_ke > 0 ? final_ke / peak_ke : NAN, 0.01);
  r.bound("escaped_particles", static_cast<double>(escaped_ids.size()), 0.5);
  r.metrics["final_to_peak_momentum"] = peak_p > 0 ? final_p / peak_p : NAN;
  r.metrics["peak_kinetic_energy"] = peak_ke;
  r.metrics["injected_volume"] = injected;
  r.metrics["absorbed_fraction"] = injected > 0 ? absorbed / injected : NAN;
  r.metrics["spacing"] = dx;
  r.note = "a 1 m/s jet of radius 2 cm for 0.5 s into a slab of phi 0.5, k 1e-7 m^2; end " +
           std::to_string(end).substr(0, 3) + " s" +
           (stopped.empty() ? "" : "; stopped: " + stopped.substr(0, 300));
  r.wall_s = seconds_since(t0);
  r.decide();
  return r;
}

}  // namespace pec::validation

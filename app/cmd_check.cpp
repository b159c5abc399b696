#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "app/commands.hpp"
#include "core/memory_estimate.hpp"
#include "core/physics/peridynamics.hpp"
#include "core/pipeline.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"
#include "core/simulation.hpp"

namespace pec::app {

int cmd_check(const std::string& arg, double resolution) {
  Scene scene;
  ParticleState s;
  SamplingReport rep;
  try {
    scene = resolve_scene(arg, resolution);
    s = build_particles(scene, &rep);
  } catch (const SceneError& e) {
    std::cerr << "pec check: error in scene '" << arg << "': " << e.what() << "\n";
    return kExitBadInput;
  }
  const std::size_t nf = s.count(Kind::Fluid), nb = s.count(Kind::Boundary);
  std::printf("scene %s (%s): valid\n", scene.name.c_str(), scene.source.c_str());
  std::printf("  spacing %g m, support radius %g m, domain [%g %g %g] - [%g %g %g]\n",
              scene.spacing, scene.support_radius(), scene.domain_min.x, scene.domain_min.y,
              scene.domain_min.z, scene.domain_max.x, scene.domain_max.y, scene.domain_max.z);
  for (std::size_t i = 0; i < scene.fluids.size(); ++i)
    std::printf("  fluid    %-16s %-14s %9zu particles  rho0 %g kg/m^3, mu %g Pa s\n",
                scene.fluids[i].name.c_str(), shape_type_name(scene.fluids[i].shape.type),
                rep.fluid_counts[i], scene.fluids[i].density, scene.fluids[i].viscosity);
  if (scene.phase_count() > 1) {
    std::printf("  phases  ");
    for (const Phase& ph : scene.phases)
      std::printf(" %s (rho %g kg/m^3, mu %g Pa s)", ph.name.c_str(), ph.density, ph.viscosity);
    std::printf(
        "\n  mixture  drift %g, relaxation time %g s, diffusion %g m^2/s, max fraction "
        "change %g\n",
        scene.mixture.drift, scene.mixture.relaxation_time, scene.mixture.diffusion,
        scene.mixture.max_fraction_change);
  }
  {
    const EmitterState probe(scene, 0);
    for (std::size_t k = 0; k < scene.emitters.size(); ++k) {
      const Emitter& e = scene.emitters[k];
      const double layers = e.speed * (std::min(e.end, scene.time.end) - e.start) / scene.spacing;
      const std::size_t per_layer = probe.layer_size(k);
      std::printf(
          "  emitter  %-16s radius %g m, %g m/s, t in [%g, %g] s: %zu particles a layer, "
          "about %.0f in all, rho %g kg/m^3\n",
          e.name.c_str(), e.radius, e.speed, e.start, std::min(e.end, scene.time.end), per_layer,
          std::max(0.0, std::floor(layers)) * double(per_layer), e.density);
    }
  }
  const std::vector<std::size_t> sheets =
      wall_sheet_particles(s, scene.support_radius(), scene.boundaries.size());
  for (std::size_t i = 0; i < scene.boundaries.size(); ++i) {
    std::printf("  boundary %-16s %-14s %9zu particles  %d layers%s\n",
                scene.boundaries[i].name.c_str(), shape_type_name(scene.boundaries[i].shape.type),
                rep.boundary_counts[i], scene.boundaries[i].layers,
                scene.boundaries[i].motion.active ? ", kinematic" : "");
    if (sheets[i] > 0)
      std::printf(
          "           warning: %zu of its particles lie in a sheet one particle thick: a solid "
          "there has no face to rest on and falls through (docs/physics.md, \"Solid-wall "
          "contact\"); make the shape two or more spacings thick\n",
          sheets[i]);
  }
  const SimParams params = SimParams::from_scene(scene);
  for (std::size_t i = 0; i < scene.solids.size(); ++i) {
    const SolidBody& b = scene.solids[i];
    std::printf(
        "  solid    %-16s %-14s %9zu particles  rho %g kg/m^3, E %g Pa, nu %g, c_p %.3g m/s, "
        "%zu handle(s)%s%s\n",
        b.name.c_str(), shape_type_name(b.shape.type), rep.solid_counts[i], b.density, b.young,
        b.poisson, p_wave_speed(params.solids[i].bulk, params.solids[i].shear, b.density),
        b.handles.size(), std::isfinite(b.critical_stretch) ? ", breaks" : "",
        std::isfinite(b.yield_stretch) ? ", plastic" : "");
    if (b.porous.microscale.active) {
      const MicroscaleSampling ms = microscale_sampling(s, scene, i);
      std::printf(
          "           microscale: c %g, zeta %g N/m; capillary porosity (Eq. 19) %.3g to %.3g "
          "over %zu pore particles\n",
          b.porous.microscale.coefficient, b.porous.microscale.surface_tension, ms.min_porosity,
          ms.max_porosity, ms.particles);
      if (ms.in_lines > 0)
        std::printf(
            "           warning: %zu pore particles lie in cavities one particle across: their "
            "capillary lift is about half the law's (docs/physics.md, \"Microscale pores\"); "
            "sample the narrowest cavity two or more spacings wide\n",
            ms.in_lines);
    }
  }
  const std::size_t ns = s.count(Kind::Solid);
  std::printf(
      "  total %zu particles (%zu fluid, %zu boundary, %zu solid); removed: %zu outside the "
      "domain, %zu fluid overlapping a wall or solid\n",
      s.size(), nf, nb, ns, rep.removed_outside, rep.removed_overlap);
  if (ns > 0)
    std::printf("  bonds %zu (%.1f per solid particle); solid substep %.3g s\n", s.bonds.size(),
                double(s.bonds.size()) / double(ns), params.solid_substep());

  // Before anything is allocated: the host state exactly, each backend by counting its arrays.
  const MemoryEstimate mem = estimate_memory(s, scene);
  const double mib = 1048576.0, n = double(s.size());
  std::printf(
      "  memory (estimate): host state %.1f MiB; cpu double %.1f MiB; cuda float %.1f MiB "
      "(%.0f bytes/particle), cuda double %.1f MiB (%.0f bytes/particle)\n",
      mem.host_state / mib, mem.cpu_double / mib, mem.cuda_float / mib, mem.cuda_float / n,
      mem.cuda_double / mib, mem.cuda_double / n);
  std::printf("  time: end %g s, frame every %g s, dt %s\n", scene.time.end, scene.time.frame_dt,
              scene.time.dt > 0 ? std::to_string(scene.time.dt).c_str() : "CFL-adaptive");

  // The step the rate checks below are judged at: the fixed dt, else dt_max (the largest the
  // CFL rule may take).
  const bool fixed = scene.time.dt > 0;
  const double dt = fixed ? scene.time.dt : scene.time.dt_max;
  const char* key = fixed ? "dt" : "dt_max";
  if (const PoreDrag drag = fastest_pore_drag(scene); drag.rate > 0) {
    std::printf("  pore drag (Eq. 8): lambda %.3g /s (solid %s), lambda %s %.2f (%s %g s%s)\n",
                drag.rate, scene.solids[drag.solid].name.c_str(), key, drag.rate * dt, key, dt,
                fixed ? "" : "; the CFL step may be smaller");
    if (drag.rate * dt > kPoreDragStep)
      std::printf(
          "           warning: lambda dt above %g makes imbibition fast (14 %% at lambda dt = "
          "0.5 in `washburn`, docs/validation.md); for rates to trust, set time.%s <= %.3g s\n",
          kPoreDragStep, key, kPoreDragStep / drag.rate);
  }

  if (scene.solver.xsph > 0 && (nf > 0 || !scene.emitters.empty())) {
    const XsphViscosity xv = xsph_viscosity(scene, dt);
    std::printf("  XSPH (solver.xsph %g) as a viscosity: %.3g m^2/s at %s %g s%s",
                scene.solver.xsph, xv.nu, key, dt, fixed ? "" : " (more at a smaller CFL step)");
    if (xv.fluid_nu > 0)
      std::printf("; %.3g x that of %s (%.3g m^2/s)\n", xv.nu / xv.fluid_nu, xv.fluid.c_str(),
                  xv.fluid_nu);
    else
      std::printf("; %s is inviscid: XSPH is its only damping\n", xv.fluid.c_str());
    if (xv.fluid_nu > 0 && xv.nu > 10 * xv.fluid_nu)
      std::printf(
          "           warning: XSPH, not the fluid's viscosity, sets the damping here (bodies sink "
          "slower, flows calm sooner: docs/physics.md, XSPH); solver.xsph 0 leaves the fluid's "
          "own\n");
  }

  auto backend = make_backend("cpu", Precision::Double);
  Pipeline pipe(*backend, scene);
  std::printf("  passes:");
  for (const auto& n : pipe.pass_names()) std::printf(" %s", n.c_str());
  std::printf("\n");
  return kExitOk;
}

}  // namespace pec::app

#include <filesystem>
#include <memory>
#include <stdexcept>

#include "core/io/stats_csv.hpp"
#include "core/scene/particles.hpp"
#include "core/scene/scene_loader.hpp"
#include "validation/cases/cases.hpp"

namespace pec::validation {

nlohmann::json builtin_case_scene(const std::string& name, double dx, double end, double frame_dt) {
  const std::string* text = builtin_scene_text(name);
  if (!text) throw std::invalid_argument("no built-in scene '" + name + "'");
  nlohmann::json j = nlohmann::json::parse(*text);
  if (dx > 0) j["spacing"] = dx;
  if (end > 0) j["time"]["end"] = end;
  if (frame_dt > 0) j["time"]["frame_dt"] = frame_dt;
  return j;
}

RunTotals run_case_scene(const nlohmann::json& scene_json, const std::string& name,
                         const CaseOptions& opt, const Simulation::FrameCallback& on_frame,
                         const std::function<void(ParticleState&)>& prepare) {
  nlohmann::json j = scene_json;
  merge_overrides(j, opt);
  if (opt.dt > 0) j["time"]["dt"] = opt.dt;
  const Scene scene = load_scene(j, "validation:" + name);
  ParticleState initial = build_particles(scene);
  if (prepare) prepare(initial);
  auto backend = make_backend(opt.backend, opt.precision);
  Simulation sim(scene, *backend, initial);
  std::unique_ptr<StatsCsv> stats;
  if (!opt.out_dir.empty()) {
    const std::filesystem::path dir = std::filesystem::path(opt.out_dir) / name;
    std::filesystem::create_directories(dir);
    stats = std::make_unique<StatsCsv>((dir / "stats.csv").string(), scene.phase_count());
  }
  const RunTotals totals = sim.run({}, [&](const ParticleState& s, const FrameInfo& f) {
    if (stats) stats->row(f, s.size());
    on_frame(s, f);
  });
  if (opt.on_run) opt.on_run(initial.size(), totals);
  return totals;
}

}  // namespace pec::validation

#pragma once
// Algorithm 1 of the seed paper as an ordered list of the passes a scene needs, each timed.
// DFSPH splits the paper's single "pressure force" step in two: the divergence solve runs
// right after the neighbour search on the velocities of the last step, the density solve
// after all non-pressure forces (Bender & Koschier 2017, Alg. 1).

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/backend.hpp"
#include "core/scene/emitter.hpp"
#include "core/scene/scene.hpp"

namespace pec {

// A pass produced a non-finite value or a speed above the scene's limit.
struct NonFiniteError : std::runtime_error {
  std::string pass;
  std::int64_t particle_id;
  NonFiniteError(const std::string& what, std::string pass_name, std::int64_t id)
      : std::runtime_error(what), pass(std::move(pass_name)), particle_id(id) {}
};

struct PassTimer {
  std::string name;
  double total_s = 0;
  std::int64_t calls = 0;
};

struct StepInfo {
  SolveInfo divergence;
  SolveInfo density;
  std::size_t emitted = 0;  // particles the emitters added at the step's start
};

class Pipeline {
 public:
  // Emitted particles get ids from first_new_id on: pass first_free_id(state) (core/
  // simulation.hpp) when the scene has emitters; backends refuse ids that are not new.
  Pipeline(Backend& backend, const Scene& scene, std::int64_t first_new_id = 0);

  // One time step from t to t + dt. Throws NonFiniteError naming the pass and the particle.
  StepInfo step(double t, double dt);

  // Pass k of pass_names() alone, untimed and unchecked (the cross-backend comparison runs
  // the passes one by one).
  void run_pass(std::size_t k, double t, double dt, StepInfo& info) {
    passes_.at(k).run(t, dt, info);
  }

  std::vector<std::string> pass_names() const;
  const EmitterState& emitters() const { return emitters_; }
  EmitterState& emitters() { return emitters_; }
  // One per pass, then "state_check": the checks after every pass of a step, one call a step
  // (part of the time a step takes: summary.json's rates count it).
  const std::vector<PassTimer>& timers() const { return timers_; }
  // Check every pass's output for NaN/Inf and runaway speed (on by default).
  void set_check_finite(bool on) { check_finite_ = on; }

 private:
  struct Pass {
    std::string name;
    std::function<void(double t, double dt, StepInfo&)> run;
  };
  // Throws NonFiniteError for the bad value a check after `pass` found, with the particle's
  // state as the backend holds it now (on a backend that checks on its device, after the
  // step's later passes).
  [[noreturn]] void report(const std::string& pass, const NonFinite& bad);
  void add_porous_passes();

  Backend& backend_;
  EmitterState emitters_;
  std::vector<Pass> passes_;
  std::vector<PassTimer> timers_;
  bool check_finite_ = true;
};

}  // namespace pec

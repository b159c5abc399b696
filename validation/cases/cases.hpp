#pragma once
// The analytic validation cases, and what they share: build a scene from JSON, run it on
// the chosen backend, hand every frame to the case.

#include <nlohmann/json.hpp>

#include "core/simulation.hpp"
#include "validation/report.hpp"

namespace pec::validation {

CaseResult run_hydrostatic(const CaseOptions& opt);
CaseResult run_dam_break(const CaseOptions& opt);

// Loads the scene (through the same validation as a scene file), samples it, runs it and
// calls on_frame for every frame; writes NAME/stats.csv under opt.out_dir when it is set.
RunTotals run_case_scene(const nlohmann::json& scene_json, const std::string& name,
                         const CaseOptions& opt, const Simulation::FrameCallback& on_frame);

}  // namespace pec::validation

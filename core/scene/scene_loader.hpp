#pragma once
// JSON -> Scene, with every key validated (see docs/scene-format.md). Unknown keys, missing
// required keys, wrong types and values out of range throw SceneError naming the key path.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/scene/scene.hpp"

namespace pec {

Scene load_scene(const nlohmann::json& j, const std::string& source);
// Parses JSON text; text that is not JSON is a SceneError naming `source`.
Scene load_scene_text(const std::string& text, const std::string& source);
// Parses a file; a missing file or text that is not JSON is a SceneError naming the file.
Scene load_scene_file(const std::string& path);
// SCENE of the command line: an existing file, else a built-in scene name.
// resolution: particles per length relative to the scene's (the spacing is divided by it;
// 0.5 samples 1/8 of the particles); 1 leaves the scene as written.
// solver: keys merged into the scene's "solver" object before it is validated (`--solver`).
Scene resolve_scene(const std::string& name_or_path, double resolution = 1.0,
                    const nlohmann::json& solver = nlohmann::json());
// The scene JSON with its spacing divided by `resolution` (SceneError for resolution
// outside (0, 16], or a scene without a numeric spacing to scale).
void scale_resolution(nlohmann::json& scene, double resolution, const std::string& source);
nlohmann::json resolve_scene_json(const std::string& name_or_path, std::string& source);

std::vector<std::string> builtin_scene_names();
// nullptr if there is no built-in scene of that name.
const std::string* builtin_scene_text(const std::string& name);

}  // namespace pec

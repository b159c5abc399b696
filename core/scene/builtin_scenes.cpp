#include <utility>
#include <vector>

#include "core/scene/scene_loader.hpp"

namespace pec {

const std::vector<std::pair<std::string, std::string>>& builtin_scene_table();  // generated

std::vector<std::string> builtin_scene_names() {
  std::vector<std::string> names;
  for (const auto& e : builtin_scene_table()) names.push_back(e.first);
  return names;
}

const std::string* builtin_scene_text(const std::string& name) {
  for (const auto& e : builtin_scene_table())
    if (e.first == name) return &e.second;
  return nullptr;
}

}  // namespace pec

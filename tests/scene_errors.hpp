#pragma once
// Shared by the scene-key tests: a scene must be refused with this key path and text.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "core/scene/scene_loader.hpp"

namespace pec::test {

inline void expect_scene_error(const nlohmann::json& j, const std::string& path,
                               const std::string& text) {
  try {
    pec::load_scene(j, "test");
    ADD_FAILURE() << "accepted a scene that should fail at " << path;
  } catch (const pec::SceneError& e) {
    EXPECT_EQ(e.path, path) << e.what();
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

}  // namespace pec::test

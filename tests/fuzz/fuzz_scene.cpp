// libFuzzer target: any bytes as a scene file. A scene is accepted or refused with a
// SceneError; anything else (a crash, another exception, a hang, a sanitizer report) is a bug.

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "core/scene/scene_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const pec::Scene scene = pec::load_scene_text(text, "fuzz");
    (void)scene;
  } catch (const pec::SceneError&) {
  }
  return 0;
}

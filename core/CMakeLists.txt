# Embed the built-in scenes (scenes/*.json) so `pec run NAME` works from any directory.
file(GLOB PEC_SCENE_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenes/*.json)
set(PEC_BUILTIN_CPP ${CMAKE_CURRENT_BINARY_DIR}/builtin_scenes_data.cpp)
add_custom_command(
  OUTPUT ${PEC_BUILTIN_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${PEC_BUILTIN_CPP} -DDIR=${PROJECT_SOURCE_DIR}/scenes
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedScenes.cmake
  DEPENDS ${PEC_SCENE_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedScenes.cmake
  COMMENT "Embedding built-in scenes")

add_library(pec_core STATIC
  state.cpp
  memory_estimate.cpp
  backend.cpp
  pipeline.cpp
  simulation.cpp
  physics/peridynamics_fit.cpp
  scene/shapes.cpp
  scene/mesh.cpp
  scene/json_reader.cpp
  scene/scene_loader.cpp
  scene/particles.cpp
  scene/emitter.cpp
  scene/builtin_scenes.cpp
  io/atomic_file.cpp
  io/checkpoint.cpp
  io/vtu_writer.cpp
  io/vtu_reader.cpp
  io/stats_csv.cpp
  ${PEC_BUILTIN_CPP})
target_include_directories(pec_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pec_core
  PUBLIC nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX
  PRIVATE tinyobjloader::tinyobjloader_double Eigen3::Eigen pec_warnings)
target_compile_definitions(pec_core PUBLIC PEC_VERSION="${PROJECT_VERSION}")

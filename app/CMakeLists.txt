add_executable(pec main.cpp cmd_run.cpp cmd_check.cpp cmd_validate.cpp cmd_render.cpp)
target_link_libraries(pec PRIVATE pec_validation pec_render CLI11::CLI11 pec_warnings)
set_target_properties(pec PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

# The headless renderer of `pec render` (frames to PNG through libpng).
add_library(pec_render STATIC png_writer.cpp splat.cpp render_frames.cpp)
target_link_libraries(pec_render PUBLIC pec_core PNG::PNG PRIVATE OpenMP::OpenMP_CXX pec_warnings)

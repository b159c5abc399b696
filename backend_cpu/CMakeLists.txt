add_library(pec_cpu STATIC
  neighbor_grid.cpp
  cpu_backend.cpp
  dfsph.cpp
  fluid_forces.cpp)
target_link_libraries(pec_cpu PUBLIC pec_core OpenMP::OpenMP_CXX PRIVATE pec_warnings)

add_library(pec_validation STATIC
  factory.cpp
  report.cpp
  compare.cpp
  convergence.cpp
  plot.cpp
  cross_states.cpp
  cases/cross.cpp
  cases/precision_limits.cpp
  cases/run_case.cpp
  cases/hydrostatic.cpp
  cases/mixture.cpp
  cases/porous.cpp
  cases/washburn.cpp
  cases/jurin.cpp
  cases/capillary_rise.cpp
  cases/injection.cpp
  cases/duck.cpp
  cases/stability.cpp
  cases/scenes.cpp
  cases/funnel_scenes.cpp
  cases/filter_scene.cpp
  cases/compare_models.cpp
  cases/dam_break.cpp
  cases/solid.cpp)
target_link_libraries(pec_validation
  PUBLIC pec_core pec_cpu pec_cuda Eigen3::Eigen
  PRIVATE pec_warnings)

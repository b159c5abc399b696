add_executable(pec_bench bench_fluid.cpp)
target_link_libraries(pec_bench PRIVATE pec_validation benchmark::benchmark pec_warnings)

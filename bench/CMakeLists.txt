add_executable(pec_bench bench_passes.cpp)
target_link_libraries(pec_bench PRIVATE pec_validation benchmark::benchmark pec_warnings)

add_executable(pec_chunk_balance chunk_balance.cpp)
target_link_libraries(pec_chunk_balance PRIVATE pec_cpu pec_warnings)

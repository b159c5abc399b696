# libFuzzer targets (scripts/fuzz builds them with clang, everything instrumented with
# -fsanitize=fuzzer-no-link,address,undefined; the targets link libFuzzer's main).
foreach(t fuzz_scene fuzz_checkpoint)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE pec_core)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()

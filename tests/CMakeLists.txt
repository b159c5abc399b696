include(GoogleTest)

add_executable(pec_tests
  test_kernels.cpp
  test_neighbors.cpp
  test_shapes.cpp
  test_io.cpp
  test_scene.cpp
  test_dfsph.cpp
  test_suitesparse.cpp
  test_cuda_device.cpp
  test_cross_backend.cpp
  test_solid.cpp
  test_pd_fit.cpp
  test_mixture.cpp
  test_porous.cpp
  test_porous_baselines.cpp
  test_validation_cases.cpp
  test_checkpoint.cpp
  test_render.cpp
  test_mesh.cpp
  test_microscale.cpp)
target_link_libraries(pec_tests PRIVATE pec_validation pec_render GTest::gtest_main
  SuiteSparse::CHOLMOD Eigen3::Eigen)
target_compile_definitions(pec_tests PRIVATE
  PEC_BINARY="$<TARGET_FILE:pec>" PEC_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(pec_tests pec)
gtest_discover_tests(pec_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# The validation cases of the foundation issue, CI-sized (--quick, label validation) and full
# (label long). `ctest -L validation` runs the quick ones; see docs/validation.md for where
# they stand against their limits.
foreach(c hydrostatic dam_break elastic_bar wave_speed solid_momentum fracture cantilever floating
          phase_conservation phase_bounds separation diffusion softening swelling
          absorption_conservation impermeable darcy compression washburn jurin capillary_rise injection_energy duck duck_scene swell_scene cracker_scene cookie_scene imbibition_scene wring_scene plug_scene bunny_scene porous_block_scene compression_scene phase_absorb_scene
          compare_models stability
          convergence)
  add_test(NAME validate_${c}_quick
           COMMAND pec validate ${c} --quick --out ${CMAKE_CURRENT_BINARY_DIR}/validate_${c}_quick)
  set_tests_properties(validate_${c}_quick PROPERTIES LABELS "validation;quick" TIMEOUT 900)
  add_test(NAME validate_${c}_full
           COMMAND pec validate ${c} --out ${CMAKE_CURRENT_BINARY_DIR}/validate_${c}_full)
  set_tests_properties(validate_${c}_full PROPERTIES LABELS "validation;long" TIMEOUT 7200)
endforeach()

# The quick cases the default test command runs too (scripts/test: labels unit and ci): the
# ones that pass with margin and take at most ~80 s each on one thread (together ~440 s, ~4
# min on CI's 2 cores beside the unit tests; docs/validation.md lists the others and why).
# A high cost starts them first, so they run beside the unit tests instead of after them.
set(PEC_CI_CASES compression elastic_bar injection_energy swell_scene cracker_scene
                 imbibition_scene wring_scene plug_scene porous_block_scene bunny_scene)
foreach(c ${PEC_CI_CASES})
  set_tests_properties(validate_${c}_quick PROPERTIES LABELS "validation;quick;ci" COST 1000)
endforeach()

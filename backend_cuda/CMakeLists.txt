if(PEC_HAVE_CUDA)
  add_library(pec_cuda STATIC
    device_query.cu
    cuda_backend.cu
    neighbor_search.cu
    dfsph.cu
    fluid_forces.cu
    mixture.cu
    solid_forces.cu
    porous.cu)
  target_compile_options(pec_cuda PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr -diag-suppress=20012 -Xcompiler=-fopenmp>)
  set_target_properties(pec_cuda PROPERTIES CUDA_SEPARABLE_COMPILATION OFF)
  target_compile_definitions(pec_cuda PUBLIC PEC_HAVE_CUDA=1)
else()
  add_library(pec_cuda STATIC device_query_none.cpp)
endif()
target_link_libraries(pec_cuda PUBLIC pec_core)

# FindSuiteSparse: Debian 12's SuiteSparse 5.12 ships neither a CMake config nor
# pkg-config files, so locate the headers and libraries directly.
#
# Components: CHOLMOD, UMFPACK (each pulls in the ordering libraries it needs).
# Imported targets: SuiteSparse::config, SuiteSparse::CHOLMOD, SuiteSparse::UMFPACK.

include(FindPackageHandleStandardArgs)

find_path(SuiteSparse_INCLUDE_DIR NAMES SuiteSparse_config.h PATH_SUFFIXES suitesparse)
find_library(SuiteSparse_config_LIBRARY NAMES suitesparseconfig)
foreach(lib amd camd colamd ccolamd cholmod umfpack)
  string(TOUPPER ${lib} LIB)
  find_library(SuiteSparse_${LIB}_LIBRARY NAMES ${lib})
endforeach()
find_package(BLAS QUIET)
find_package(LAPACK QUIET)

set(_ss_required SuiteSparse_INCLUDE_DIR SuiteSparse_config_LIBRARY)
foreach(comp ${SuiteSparse_FIND_COMPONENTS})
  if(SuiteSparse_${comp}_LIBRARY)
    set(SuiteSparse_${comp}_FOUND TRUE)
  endif()
endforeach()
find_package_handle_standard_args(SuiteSparse
  REQUIRED_VARS ${_ss_required}
  HANDLE_COMPONENTS)

if(SuiteSparse_FOUND AND NOT TARGET SuiteSparse::config)
  add_library(SuiteSparse::config UNKNOWN IMPORTED)
  set_target_properties(SuiteSparse::config PROPERTIES
    IMPORTED_LOCATION "${SuiteSparse_config_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${SuiteSparse_INCLUDE_DIR}")
  foreach(lib AMD CAMD COLAMD CCOLAMD)
    if(SuiteSparse_${lib}_LIBRARY)
      add_library(SuiteSparse::${lib} UNKNOWN IMPORTED)
      set_target_properties(SuiteSparse::${lib} PROPERTIES
        IMPORTED_LOCATION "${SuiteSparse_${lib}_LIBRARY}"
        INTERFACE_LINK_LIBRARIES SuiteSparse::config)
    endif()
  endforeach()
  set(_ss_linear_algebra "")
  if(LAPACK_FOUND)
    list(APPEND _ss_linear_algebra ${LAPACK_LIBRARIES})
  endif()
  if(BLAS_FOUND)
    list(APPEND _ss_linear_algebra ${BLAS_LIBRARIES})
  endif()
  if(SuiteSparse_CHOLMOD_LIBRARY)
    add_library(SuiteSparse::CHOLMOD UNKNOWN IMPORTED)
    set_target_properties(SuiteSparse::CHOLMOD PROPERTIES
      IMPORTED_LOCATION "${SuiteSparse_CHOLMOD_LIBRARY}"
      INTERFACE_LINK_LIBRARIES
        "SuiteSparse::AMD;SuiteSparse::CAMD;SuiteSparse::COLAMD;SuiteSparse::CCOLAMD;SuiteSparse::config;${_ss_linear_algebra}")
  endif()
  if(SuiteSparse_UMFPACK_LIBRARY)
    add_library(SuiteSparse::UMFPACK UNKNOWN IMPORTED)
    set_target_properties(SuiteSparse::UMFPACK PROPERTIES
      IMPORTED_LOCATION "${SuiteSparse_UMFPACK_LIBRARY}"
      INTERFACE_LINK_LIBRARIES "SuiteSparse::CHOLMOD;SuiteSparse::AMD;SuiteSparse::config;${_ss_linear_algebra}")
  endif()
endif()
mark_as_advanced(SuiteSparse_INCLUDE_DIR SuiteSparse_config_LIBRARY)

# impm: incompressible and explicit material point methods on deal.II.
cmake_minimum_required(VERSION 3.13.4)

find_package(deal.II 9.4 QUIET HINTS ${deal.II_DIR} ${DEAL_II_DIR} $ENV{DEAL_II_DIR})
if(NOT ${deal.II_FOUND})
  message(FATAL_ERROR "\n*** impm needs deal.II 9.4 or newer (Debian: apt-get install libdeal.ii-dev).\n"
                      "*** Pass -DDEAL_II_DIR=/path/to/deal.II if it is installed elsewhere.\n")
endif()

foreach(_feature MPI TRILINOS P4EST HDF5 LAPACK)
  if(NOT DEAL_II_WITH_${_feature})
    message(FATAL_ERROR "\n*** impm needs deal.II built with ${_feature} "
                        "(DEAL_II_WITH_${_feature} is OFF in ${DEAL_II_PATH}).\n"
                        "*** Debian's libdeal.ii-dev has it; a hand-built deal.II must be reconfigured "
                        "with -DDEAL_II_WITH_${_feature}=ON.\n")
  endif()
endforeach()

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type (Release | Debug)" FORCE)
endif()

deal_ii_initialize_cached_variables()
project(impm VERSION 0.1.0 LANGUAGES CXX)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

configure_file(${CMAKE_SOURCE_DIR}/include/impm/core/version.h.in
               ${CMAKE_BINARY_DIR}/include/impm/core/version.h @ONLY)

# One folder per module (doc/architecture.md).
file(GLOB_RECURSE IMPM_LIBRARY_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/source/*.cc)
list(REMOVE_ITEM IMPM_LIBRARY_SOURCES ${CMAKE_SOURCE_DIR}/source/main.cc)

add_library(impm_library SHARED ${IMPM_LIBRARY_SOURCES})
target_include_directories(impm_library PUBLIC ${CMAKE_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/include)
deal_ii_setup_target(impm_library)
# zlib: the points' VTU pieces are compressed array by array (doc/output.md).
find_package(ZLIB REQUIRED)
target_link_libraries(impm_library ZLIB::ZLIB)
# The particle kernels: vectorized for this machine's instruction set (AVX2 and
# FMA; not AVX-512, which valgrind cannot run and Zen 4 splits in halves).
file(GLOB IMPM_KERNEL_SOURCES ${CMAKE_SOURCE_DIR}/source/methods/explicit/explicit_mpm*.cc)
set_source_files_properties(${IMPM_KERNEL_SOURCES}
  ${CMAKE_SOURCE_DIR}/source/particles/material_points.cc
  PROPERTIES COMPILE_OPTIONS "-O3;-march=native;-mno-avx512f")

add_executable(impm ${CMAKE_SOURCE_DIR}/source/main.cc)
target_link_libraries(impm impm_library)
deal_ii_setup_target(impm)

# The runner that deal.II-style .prm tests invoke (tests/README.md).
add_executable(impm-test-runner ${CMAKE_SOURCE_DIR}/tests/runner/test_runner.cc)
target_link_libraries(impm-test-runner impm_library)
deal_ii_setup_target(impm-test-runner)

enable_testing()
add_subdirectory(tests)

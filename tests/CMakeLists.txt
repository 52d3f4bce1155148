# deal.II-style tests: NAME.cc (a program writing to deallog) or NAME.prm (a run
# of impm through impm-test-runner), compared with NAME.output by numdiff.
set(TEST_LIBRARIES impm_library)
set(TEST_TARGET impm-test-runner)
include_directories(${CMAKE_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
deal_ii_pickup_tests()

# The tests are named tests/NAME[.mpirun=N].release or .debug, after the
# build type (scripts/test --debug). Two properties per test:
# - The tests of one .cc program (the serial run and its mpirun=N variants)
#   share the program's build and its interrupt guard file: run_test.cmake
#   deletes a guard file it finds, which makes the other test rebuild the
#   program while it is being linked (a CI run failed so). deal.II orders
#   only the MPI variants among themselves; a lock orders all of them.
# - A test on N ranks takes N of ctest's slots, at most the cores (deal.II
#   counts N / 2 above 2 ranks and 1 below, for hyperthreads): beside another
#   test, a 2-rank run's ranks wait for each other in turns on a 2-core
#   machine (obstacle_dam_break.mpirun=2: 27 s alone, 226 s beside others).
string(TOLOWER "${CMAKE_BUILD_TYPE}" _impm_build_suffix)
cmake_host_system_information(RESULT _impm_cores QUERY NUMBER_OF_LOGICAL_CORES)
file(GLOB _impm_outputs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*.output)
foreach(_output ${_impm_outputs})
  string(REGEX REPLACE "output$" "${_impm_build_suffix}" _test "tests/${_output}")
  if(NOT TEST ${_test})
    continue()
  endif()
  string(REGEX REPLACE "\\..*$" "" _name "${_output}")
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_name}.cc)
    set_tests_properties(${_test} PROPERTIES RESOURCE_LOCK impm_program_${_name})
  endif()
  if(_output MATCHES "\\.mpirun=([0-9]+)\\.output$")
    set(_ranks ${CMAKE_MATCH_1})
    if(_ranks GREATER _impm_cores)
      set(_ranks ${_impm_cores})
    endif()
    set_tests_properties(${_test} PROPERTIES PROCESSORS ${_ranks})
  endif()
endforeach()

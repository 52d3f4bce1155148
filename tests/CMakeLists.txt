# deal.II-style tests: NAME.cc (a program writing to deallog) or NAME.prm (a run
# of impm through impm-test-runner), compared with NAME.output by numdiff.
set(TEST_LIBRARIES impm_library)
set(TEST_TARGET impm-test-runner)
include_directories(${CMAKE_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
deal_ii_pickup_tests()

# The tests of one .cc program (the serial run and its mpirun=N variants)
# share the program's build and its interrupt guard file: run_test.cmake
# deletes a guard file it finds, which makes the other test rebuild the
# program while it is being linked (a CI run failed so). deal.II orders
# only the MPI variants among themselves; this lock orders all of them.
# The tests are named tests/NAME[.mpirun=N].release or .debug, after the
# build type (scripts/test --debug).
string(TOLOWER "${CMAKE_BUILD_TYPE}" _impm_build_suffix)
file(GLOB _impm_test_programs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
foreach(_program ${_impm_test_programs})
  get_filename_component(_name ${_program} NAME_WE)
  file(GLOB _outputs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${_name}.*output)
  foreach(_output ${_outputs})
    string(REGEX REPLACE "output$" "${_impm_build_suffix}" _test "tests/${_output}")
    if(TEST ${_test})
      set_tests_properties(${_test} PROPERTIES RESOURCE_LOCK impm_program_${_name})
    endif()
  endforeach()
endforeach()

# deal.II-style tests: NAME.cc (a program writing to deallog) or NAME.prm (a run
# of impm through impm-test-runner), compared with NAME.output by numdiff.
set(TEST_LIBRARIES impm_library)
set(TEST_TARGET impm-test-runner)
include_directories(${CMAKE_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
deal_ii_pickup_tests()

# deal.II's macro builds a test program inside its first test. A program that
# serves two tests (the serial run and an mpirun=N run) is then built by both
# at once under ctest -j and one of them links a half-written object file.
# scripts/test builds every program first through this target.
file(GLOB _impm_test_programs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_custom_target(impm-test-programs)
foreach(_program ${_impm_test_programs})
  get_filename_component(_name ${_program} NAME_WE)
  if(TARGET tests.${_name}.release)
    add_dependencies(impm-test-programs tests.${_name}.release)
  endif()
endforeach()

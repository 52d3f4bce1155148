# deal.II-style tests: NAME.cc (a program writing to deallog) or NAME.prm (a run
# of impm through impm-test-runner), compared with NAME.output by numdiff.
set(TEST_LIBRARIES impm_library)
set(TEST_TARGET impm-test-runner)
include_directories(${CMAKE_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
deal_ii_pickup_tests()

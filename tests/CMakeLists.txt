find_package(GTest REQUIRED)
include(GoogleTest)

# tcpfinger_add_test(<name> <sources>...): one GoogleTest program, its tests registered in ctest
function(tcpfinger_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE tcpfinger::core GTest::gtest_main tcpfinger_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    TCPFINGER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TCPFINGER_CLI="$<TARGET_FILE:tcpfinger>")
  add_dependencies(${name} tcpfinger)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# model: kinematics, dynamics, energy, independent algorithms
# integration: solvers, breakpoints, convergence
tcpfinger_add_test(test_integration test_integration.cpp)
# config and CLI: bad inputs
# muscle
tcpfinger_add_test(test_muscle test_muscle.cpp)
# analysis: compare, sensitivity, sweep, fit
# outputs: plots, animation, report

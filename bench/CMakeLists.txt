find_package(benchmark REQUIRED)

# tcpfinger_add_benchmark(<name> <sources>...): a Google Benchmark program (not run by ctest)
function(tcpfinger_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE tcpfinger::core benchmark::benchmark tcpfinger_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE TCPFINGER_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TCPFINGER_CLI="$<TARGET_FILE:tcpfinger>")
endfunction()

tcpfinger_add_benchmark(bench_dynamics bench_dynamics.cpp)
tcpfinger_add_benchmark(bench_simulate bench_simulate.cpp)
tcpfinger_add_benchmark(bench_fit bench_fit.cpp)
tcpfinger_add_benchmark(bench_sweep bench_sweep.cpp)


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
# planar chains of 1 to 6 links (issue 28): forward dynamics and Jacobians, ratios to N = 3
tcpfinger_add_benchmark(bench_planar_chain bench_planar_chain.cpp)
tcpfinger_add_benchmark(bench_simulate bench_simulate.cpp)
# the C++ side of Python's Simulator.step (bench/python_stepper.py times the Python side)
tcpfinger_add_benchmark(bench_stepper bench_stepper.cpp)
tcpfinger_add_benchmark(bench_fit bench_fit.cpp)
tcpfinger_add_benchmark(bench_sweep bench_sweep.cpp)
tcpfinger_add_benchmark(bench_stops bench_stops.cpp)
# the work budget's calibration (simulation.max_work): counted work against CPU time
tcpfinger_add_benchmark(bench_budget bench_budget.cpp)

# the race against MuJoCo 2.2.2's RK4 (Debian libmujoco-dev, found as in tests/CMakeLists.txt)
find_library(TCPFINGER_MUJOCO_LIBRARY mujoco)
find_path(TCPFINGER_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
if(TCPFINGER_MUJOCO_LIBRARY AND TCPFINGER_MUJOCO_INCLUDE_DIR)
  tcpfinger_add_benchmark(bench_mujoco_race bench_mujoco_race.cpp)
  target_include_directories(bench_mujoco_race SYSTEM PRIVATE ${TCPFINGER_MUJOCO_INCLUDE_DIR})
  target_link_libraries(bench_mujoco_race PRIVATE ${TCPFINGER_MUJOCO_LIBRARY})
else()
  message(STATUS "MuJoCo not found: bench_mujoco_race is not built")
endif()


# the Rosenbrock solver (header-only) against CVODE on Test Set problems: needs no tcpfinger::core
add_executable(bench_rosenbrock bench_rosenbrock.cpp)
target_link_libraries(bench_rosenbrock PRIVATE Eigen3::Eigen benchmark::benchmark tcpfinger_warnings
                      ${SUNDIALS_CVODES_LIB} ${SUNDIALS_NVECSERIAL_LIB})
target_include_directories(bench_rosenbrock PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_include_directories(bench_rosenbrock SYSTEM PRIVATE ${SUNDIALS_INCLUDE_DIR})
target_compile_features(bench_rosenbrock PRIVATE cxx_std_20)

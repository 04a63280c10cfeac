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
  # sanitized build (scripts/sanitize.sh): the test programs at -O1 to shorten the build; the code
  # under test (library, CLI) stays at -O2 (-Wmaybe-uninitialized is off in that build: the
  # top-level CMakeLists.txt says why)
  if(TCPFINGER_SANITIZE)
    target_compile_options(${name} PRIVATE -O1)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# model: kinematics, dynamics, energy, independent algorithms
tcpfinger_add_test(test_kinematics test_kinematics.cpp)
tcpfinger_add_test(test_dynamics test_dynamics.cpp)
tcpfinger_add_test(test_rnea test_rnea.cpp)
# planar chains of 1 to 6 links (issue 28): closed forms, an independent Lagrangian, ABA vs CRBA
tcpfinger_add_test(test_planar_chain test_planar_chain.cpp)
# exact Jacobians (forward dynamics, muscle partials, the whole right-hand side) vs numeric
tcpfinger_add_test(test_jacobian test_jacobian.cpp)
# MuJoCo cross-check (Debian libmujoco-dev 2.2.2). Its CMake package names a missing qhull include
# directory, so the library and header are found directly.
find_library(TCPFINGER_MUJOCO_LIBRARY mujoco)
find_path(TCPFINGER_MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
if(TCPFINGER_MUJOCO_LIBRARY AND TCPFINGER_MUJOCO_INCLUDE_DIR)
  tcpfinger_add_test(test_mujoco test_mujoco.cpp)
  # tcpfinger export-mjcf: the exported file in MuJoCo against tcpfinger's own runs
  tcpfinger_add_test(test_mjcf_export test_mjcf_export.cpp)
  # planar chains of 1, 2, 4, 5 and 6 links against MuJoCo (issue 28)
  tcpfinger_add_test(test_planar_chain_mujoco test_planar_chain_mujoco.cpp)
  foreach(t test_mujoco test_mjcf_export test_planar_chain_mujoco)
    target_include_directories(${t} SYSTEM PRIVATE ${TCPFINGER_MUJOCO_INCLUDE_DIR})
    target_link_libraries(${t} PRIVATE ${TCPFINGER_MUJOCO_LIBRARY})
  endforeach()
else()
  message(STATUS "MuJoCo not found: test_mujoco and test_mjcf_export are not built")
endif()
# integration: solvers, breakpoints, convergence
tcpfinger_add_test(test_integration test_integration.cpp)
# the driver's event seam with test-only events, every solver
tcpfinger_add_test(test_events test_events.cpp)
# joint limits: hard stops that hold, impacts, compliant stops (issue 12)
tcpfinger_add_test(test_limits test_limits.cpp)
tcpfinger_add_test(test_controller test_controller.cpp)
# contact with objects (issue 12): static pressing, Hunt-Crossley, onset events, bad objects
tcpfinger_add_test(test_contact test_contact.cpp)
# nothing allocates in the step loop of any solver (a malloc-counting program of its own). Not in
# the sanitized build: it replaces glibc's malloc family, which the sanitizer runtime owns there
# (docs/robustness.md)
if(NOT TCPFINGER_SANITIZE)
  tcpfinger_add_test(test_allocation test_allocation.cpp)
  # nor does any evaluation of a planar chain (issue 28)
  tcpfinger_add_test(test_planar_chain_allocation test_planar_chain_allocation.cpp)
endif()
# config and CLI: bad inputs
tcpfinger_add_test(test_cli test_cli.cpp)
# the house: rooms and includes
tcpfinger_add_test(test_architecture test_architecture.cpp)
# the first hour: unit mistakes, typos
tcpfinger_add_test(test_first_hour test_first_hour.cpp)
# the config schema and the docs generated from it
tcpfinger_add_test(test_schema test_schema.cpp)
# muscle
tcpfinger_add_test(test_muscle test_muscle.cpp)
# a muscle described by its geometry: derived values, scaling laws, bit-identical runs
tcpfinger_add_test(test_muscle_geometry test_muscle_geometry.cpp)
# several actuators ([[actuator]]): both config forms, symmetry, energy, Jacobian, bad tables
tcpfinger_add_test(test_actuators test_actuators.cpp)
# analysis: compare, sensitivity, sweep, fit
tcpfinger_add_test(test_stats test_stats.cpp)
tcpfinger_add_test(test_sensitivity test_sensitivity.cpp)
# global sensitivity estimators (Sobol, Morris) against exact indices (issue 32)
tcpfinger_add_test(test_gsa test_gsa.cpp)
# sensitivity method = "sobol" | "morris" on a model with closed-form indices, determinism
tcpfinger_add_test(test_global_sensitivity test_global_sensitivity.cpp)
tcpfinger_add_test(test_sweep test_sweep.cpp)
tcpfinger_add_test(test_analysis_cli test_analysis_cli.cpp)
# the analysis tables in the config schema: typos, ranges, --set, records
tcpfinger_add_test(test_analysis_tables test_analysis_tables.cpp)
# file safety: no output overwrites an input, devices and symlinks, bounded reads, stale temporaries
tcpfinger_add_test(test_file_safety test_file_safety.cpp)
# MAT and CSV outputs on a full file system, the outputs of a command as a set (signals, a failed
# rename), two processes writing the same outputs
tcpfinger_add_test(test_output_sets test_output_sets.cpp)
# the CSV reader: lab dialects, short messages
tcpfinger_add_test(test_csv test_csv.cpp)
# SHA-256 (FIPS 180-4 vectors) and the CSV's hash in its run record
tcpfinger_add_test(test_record_hash test_record_hash.cpp)
tcpfinger_add_test(test_fit test_fit.cpp)
# forward sensitivities and the fit's exact gradients
tcpfinger_add_test(test_fit_sensitivities test_fit_sensitivities.cpp)
# MAT-files (matio): names, both formats read back, the CLI's .mat outputs
tcpfinger_add_test(test_mat test_mat.cpp)
target_include_directories(test_mat SYSTEM PRIVATE ${MATIO_INCLUDE_DIR})
target_link_libraries(test_mat PRIVATE ${MATIO_LIB})
# outputs: plots, animation, report
tcpfinger_add_test(test_viz test_viz.cpp)
target_link_libraries(test_viz PRIVATE tcpfinger::viz)
# the report in headless Chromium (Debian package chromium; a missing browser fails the tests)
tcpfinger_add_test(test_report_browser test_report_browser.cpp)
target_link_libraries(test_report_browser PRIVATE tcpfinger::viz)

# the exported CMake package: install into the build tree, then configure, build and run a
# separate consumer project with find_package(tcpfinger), which also compiles every installed
# header from the install tree (never from the source tree)
add_test(NAME package_find_package
  COMMAND ${CMAKE_COMMAND} -E env
    bash -c "set -e; rm -rf pkg; ${CMAKE_COMMAND} --install '${PROJECT_BINARY_DIR}' --prefix \"$PWD/pkg/prefix\" > /dev/null && ${CMAKE_COMMAND} -S '${CMAKE_CURRENT_SOURCE_DIR}/package_consumer' -B pkg/build -G Ninja -DCMAKE_PREFIX_PATH=\"$PWD/pkg/prefix\" -DTCPFINGER_SOURCE_DIR='${PROJECT_SOURCE_DIR}' > /dev/null && ${CMAKE_COMMAND} --build pkg/build > /dev/null && pkg/build/consumer"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(package_find_package PROPERTIES PASS_REGULAR_EXPRESSION "q1\\(0.2 s\\) = .*, [0-9]+ installed headers compiled")

# every bundled example's outputs against their recorded SHA-256 (tests/golden/check_examples.sh):
# refactors keep results bit-identical
add_test(NAME golden_examples
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden/check_examples.sh $<TARGET_FILE:tcpfinger> ${PROJECT_SOURCE_DIR})
set_tests_properties(golden_examples PROPERTIES PASS_REGULAR_EXPRESSION "example outputs bit-identical" TIMEOUT 600)
# the golden diff report (tests/golden/golden_diff.py) names the rows, columns and differences of
# copies of a golden output perturbed at known places
add_test(NAME golden_diff_report
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/golden/test_golden_diff.py $<TARGET_FILE:tcpfinger> ${PROJECT_SOURCE_DIR})
set_tests_properties(golden_diff_report PROPERTIES PASS_REGULAR_EXPRESSION "golden diff report: 0 failed" TIMEOUT 300)

# sweep --slurm (docs/analysis.md, "On a Slurm cluster"): the job-array scripts run by hand, and
# submitted to a private single-node Slurm from Debian's slurm-wlm (root only: skipped otherwise)
add_test(NAME slurm_plan
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm.sh hand $<TARGET_FILE:tcpfinger> ${PROJECT_SOURCE_DIR})
add_test(NAME slurm_cluster
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm.sh cluster $<TARGET_FILE:tcpfinger> ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_plan slurm_cluster PROPERTIES TIMEOUT 600)
set_tests_properties(slurm_cluster PROPERTIES SKIP_RETURN_CODE 77)

# every command README.md and docs/ show in a block marked runnable (```sh runnable, ```console
# runnable) exits 0 (tests/docs/run_docs.py)
add_test(NAME docs_runnable
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_docs.py ${PROJECT_SOURCE_DIR} $<TARGET_FILE:tcpfinger>)
set_tests_properties(docs_runnable PROPERTIES PASS_REGULAR_EXPRESSION ", 0 failed" TIMEOUT 900)

# the house style (.clang-format, Google base, 100 columns): every C++ file of the tree as
# clang-format leaves it (scripts/format.sh reformats; clang-format is in scripts/debian-packages.txt,
# and a missing clang-format fails this test rather than skipping it)
find_program(TCPFINGER_CLANG_FORMAT NAMES clang-format clang-format-14)
if(NOT TCPFINGER_CLANG_FORMAT)
  set(TCPFINGER_CLANG_FORMAT clang-format)
endif()
add_test(NAME format_check
  COMMAND ${CMAKE_COMMAND} -E env CLANG_FORMAT=${TCPFINGER_CLANG_FORMAT}
    bash ${PROJECT_SOURCE_DIR}/scripts/format.sh --check)
set_tests_properties(format_check PROPERTIES TIMEOUT 300)

# the Rosenbrock solver (header-only): a light program without tcpfinger::core and the CLI
add_executable(test_rosenbrock test_rosenbrock.cpp)
target_link_libraries(test_rosenbrock PRIVATE Eigen3::Eigen GTest::gtest_main tcpfinger_warnings)
target_include_directories(test_rosenbrock PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_compile_features(test_rosenbrock PRIVATE cxx_std_20)
if(TCPFINGER_SANITIZE)
  # its replaced operator new/delete (the allocation count) are malloc/free, which is correct; GCC
  # 12 with the sanitizers inlines them into gtest's `new TestClass` and then warns of a
  # mismatched new/delete (a false positive)
  target_compile_options(test_rosenbrock PRIVATE -O1 -Wno-mismatched-new-delete)
endif()
gtest_discover_tests(test_rosenbrock DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# the Python module (tests/python, pytest from Debian's python3-pytest): one ctest test per file,
# each test in its own temporary folder; the interpreter is the one the module was built for
if(TCPFINGER_BUILD_PYTHON)
  foreach(t simulate errors input analysis mat stepper dynamics docs install safety fuzz gsa)
    add_test(NAME python_${t}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest_${t}
              ${CMAKE_CURRENT_SOURCE_DIR}/python/test_${t}.py)
    set_tests_properties(python_${t} PROPERTIES TIMEOUT 900 ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;MPLBACKEND=Agg;TCPFINGER_CLI=$<TARGET_FILE:tcpfinger>;TCPFINGER_SOURCE_DIR=${PROJECT_SOURCE_DIR};TCPFINGER_BUILD_DIR=${PROJECT_BINARY_DIR};TCPFINGER_PYTHON_INSTALL_DIR=${TCPFINGER_PYTHON_INSTALL_DIR};TCPFINGER_CMAKE=${CMAKE_COMMAND}")
  endforeach()
endif()

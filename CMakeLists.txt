cmake_minimum_required(VERSION 3.25)
project(tcpfinger VERSION 0.2.0 LANGUAGES CXX
        DESCRIPTION "Simulator for robotic fingers driven by TCP (nylon) artificial muscles")

option(TCPFINGER_WERROR "Treat compiler warnings as errors" OFF)
option(TCPFINGER_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TCPFINGER_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(TCPFINGER_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (CMakePresets.json: asan)" OFF)
option(TCPFINGER_BUILD_PYTHON "Build the Python module (import tcpfinger; docs/python.md)" ON)
option(TCPFINGER_BUILD_FUZZ_REPLAY "With the tests: the fuzz targets replayed on their corpus (ctest fuzz_replay_*)" ON)
option(TCPFINGER_FUZZ "Build the libFuzzer targets fuzz/fuzz_* (clang++-14; CMakePresets.json: fuzz; docs/robustness.md)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)

# dependencies: all from Debian packages (see README)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Ceres REQUIRED)
# SHA-256 of the CSV in its run record (io/sha256.cpp): libcrypto's EVP (Debian libssl-dev)
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
# SUNDIALS' own CMake package drags in PETSc/hypre/MPI paths; link the two libraries we use.
# CVODES (CVODE with forward sensitivities) serves both the bdf solver and the fit's exact
# gradients; CVODE itself is not linked: the two libraries export the same CVode* symbols.
find_path(SUNDIALS_INCLUDE_DIR cvodes/cvodes.h REQUIRED)
find_library(SUNDIALS_CVODES_LIB sundials_cvodes REQUIRED)
find_library(SUNDIALS_NVECSERIAL_LIB sundials_nvecserial REQUIRED)
# MAT-files (matio, with HDF5 for version 7.3)
find_path(MATIO_INCLUDE_DIR matio.h REQUIRED)
find_library(MATIO_LIB matio REQUIRED)
if(TCPFINGER_BUILD_PYTHON)
  # Debian's interpreter (with Debian's NumPy), not whichever python3 comes first on the PATH
  # (a pyenv or virtualenv one); -DPython3_EXECUTABLE=... chooses another
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the tcpfinger module and its tests")
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
  find_package(pybind11 2.10 CONFIG REQUIRED)
endif()

# warnings, per target
add_library(tcpfinger_warnings INTERFACE)
target_compile_options(tcpfinger_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wnull-dereference
                       $<$<BOOL:${TCPFINGER_WERROR}>:-Werror>)
# sanitizers, for every target of the project (each links tcpfinger_warnings); a report aborts
if(TCPFINGER_SANITIZE)
  set(_tcpfinger_san -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  # GCC 12's flow analysis under the sanitizers reports "maybe uninitialized" inside libstdc++
  # (std::function in std::regex, std::optional) where the plain build sees none: CI's sanitized
  # build failed on one such report in a standard header. The warning stays an error in the plain
  # -Werror build, which compiles the same code; here it is off
  target_compile_options(tcpfinger_warnings INTERFACE ${_tcpfinger_san} -Wno-maybe-uninitialized)
  target_link_options(tcpfinger_warnings INTERFACE ${_tcpfinger_san})
endif()
# libFuzzer (fuzz/): every target instrumented for coverage and sanitized; only clang has it
if(TCPFINGER_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TCPFINGER_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++-14; Debian clang-14 and libclang-rt-14-dev)")
  endif()
  set(_tcpfinger_fuzz -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_compile_options(tcpfinger_warnings INTERFACE ${_tcpfinger_fuzz})
  target_link_options(tcpfinger_warnings INTERFACE ${_tcpfinger_fuzz})
endif()

configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/tcpfinger/version.hpp @ONLY)

add_subdirectory(src)
add_subdirectory(apps)
if(TCPFINGER_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# a sanitized static library needs the sanitizer runtime in whatever links it: an installed
# tcpfinger::core of a TCPFINGER_SANITIZE build says so to its consumers
if(TCPFINGER_SANITIZE)
  target_link_options(tcpfinger_core INTERFACE $<INSTALL_INTERFACE:-fsanitize=address,undefined>)
  target_link_options(tcpfinger_viz INTERFACE $<INSTALL_INTERFACE:-fsanitize=address,undefined>)
endif()

if(TCPFINGER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# fuzz targets: replayed on their corpus in ctest (with the tests), libFuzzer with TCPFINGER_FUZZ
if((TCPFINGER_BUILD_TESTS AND TCPFINGER_BUILD_FUZZ_REPLAY) OR TCPFINGER_FUZZ)
  add_subdirectory(fuzz)
endif()
if(TCPFINGER_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# exported CMake package: find_package(tcpfinger) -> tcpfinger::core
include(CMakePackageConfigHelpers)
install(TARGETS tcpfinger_core tcpfinger_viz EXPORT tcpfingerTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS tcpfinger RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/tcpfinger DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/tcpfinger/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tcpfinger)
install(EXPORT tcpfingerTargets NAMESPACE tcpfinger::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tcpfinger)
configure_package_config_file(cmake/tcpfingerConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/tcpfingerConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tcpfinger)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/tcpfingerConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tcpfingerConfig.cmake
        ${CMAKE_CURRENT_BINARY_DIR}/tcpfingerConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tcpfinger)

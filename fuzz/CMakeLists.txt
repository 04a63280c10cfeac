# Fuzz targets (docs/robustness.md). Each fuzz_<name>.cpp defines LLVMFuzzerTestOneInput.
# - With the tests (unless TCPFINGER_BUILD_FUZZ_REPLAY=OFF, as in the asan preset): replay_<name>, the target with a plain main that runs it once on every
#   file of its seed corpus (fuzz/corpus/<name>) and its regressions (tests/data/fuzz/<name>),
#   registered in ctest as fuzz_replay_<name>: every finding stays fixed in every build.
# - With TCPFINGER_FUZZ=ON (clang++-14; CMakePresets.json: fuzz): fuzz_<name>, linked with
#   libFuzzer; the whole project is then built with -fsanitize=fuzzer-no-link,address,undefined.
#   scripts/fuzz.sh runs them.
set(TCPFINGER_FUZZ_TARGETS config csv experiment run_table result set mat)

function(tcpfinger_fuzz_sources target name)
  target_sources(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE tcpfinger::core tcpfinger_warnings)
  target_compile_definitions(${target} PRIVATE TCPFINGER_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(name STREQUAL "result")
    target_link_libraries(${target} PRIVATE tcpfinger_viz)
  elseif(name STREQUAL "mat")
    # reads the MAT-files back with matio itself
    target_include_directories(${target} SYSTEM PRIVATE ${MATIO_INCLUDE_DIR})
    target_link_libraries(${target} PRIVATE ${MATIO_LIB})
  elseif(name STREQUAL "set")
    # the CLI's own --set parser (cli::ConfigArgs)
    target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/apps/tcpfinger/common.cpp)
    target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/apps/tcpfinger)
    target_link_libraries(${target} PRIVATE CLI11::CLI11)
  endif()
endfunction()

set(_fuzzers)
foreach(name ${TCPFINGER_FUZZ_TARGETS})
  if(TCPFINGER_BUILD_TESTS AND TCPFINGER_BUILD_FUZZ_REPLAY)
    add_executable(replay_${name} replay_main.cpp)
    tcpfinger_fuzz_sources(replay_${name} ${name})
    set(_inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    if(EXISTS ${PROJECT_SOURCE_DIR}/tests/data/fuzz/${name})
      list(APPEND _inputs ${PROJECT_SOURCE_DIR}/tests/data/fuzz/${name})
    endif()
    add_test(NAME fuzz_replay_${name} COMMAND replay_${name} ${_inputs})
    set_tests_properties(fuzz_replay_${name} PROPERTIES PASS_REGULAR_EXPRESSION "replayed [0-9]+ inputs" TIMEOUT 600)
  endif()
  if(TCPFINGER_FUZZ)
    add_executable(fuzz_${name})
    tcpfinger_fuzz_sources(fuzz_${name} ${name})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    list(APPEND _fuzzers fuzz_${name})
  endif()
endforeach()
if(TCPFINGER_FUZZ)
  add_custom_target(fuzzers DEPENDS ${_fuzzers})
endif()

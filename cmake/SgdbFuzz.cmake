# libFuzzer targets: tests/fuzz/fuzz_<name>.cc, one file per target.
#
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DSGDB_FUZZ=ON -DSGDB_WITH_PLANNER=OFF
#   cmake --build build-fuzz --target sgdb_fuzzers
#   ctest --test-dir build-fuzz -L fuzz          # each target for SGDB_FUZZ_SECONDS
#
# With SGDB_FUZZ=ON everything is compiled with clang's coverage
# instrumentation plus ASan+UBSan, each target links libFuzzer, and ctest runs
# it (tests/fuzz/run_fuzzer.sh) for a bounded time: LABELS fuzz.  Without it,
# each target links tests/fuzz/fuzz_replay.cc instead and ctest replays its
# seeds, deterministic mutations of them and tests/fuzz/regressions/<name>/:
# LABELS corpus (seconds; also run by the ASan build).
option(SGDB_FUZZ "Build the libFuzzer targets (clang only; implies ASan+UBSan)" OFF)
set(SGDB_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz ctest runs its target")

if(SGDB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SGDB_FUZZ=ON needs clang: configure a fresh build directory with "
                        "CC=clang CXX=clang++ (found ${CMAKE_CXX_COMPILER_ID})")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# sgdb_add_fuzzer(NAME name SOURCE file LIBS libs... [DICT file])
function(sgdb_add_fuzzer)
  cmake_parse_arguments(F "" "NAME;SOURCE;DICT" "LIBS" ${ARGN})
  set(target fuzz_${F_NAME})
  if(SGDB_FUZZ)
    add_executable(${target} ${F_SOURCE})
    target_compile_definitions(${target} PRIVATE SGDB_FUZZ_LIBFUZZER=1)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${target} ${F_SOURCE} ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_replay.cc)
  endif()
  target_link_libraries(${target} PRIVATE ${F_LIBS})
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE SGDB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               SGDB_GRID_MINI="${SGDB_GRID_MINI}")
  sgdb_target_defaults(${target})
  set(regressions ${PROJECT_SOURCE_DIR}/tests/fuzz/regressions/${F_NAME})
  if(SGDB_FUZZ)
    add_test(NAME ${target}
      COMMAND ${PROJECT_SOURCE_DIR}/tests/fuzz/run_fuzzer.sh $<TARGET_FILE:${target}> ${F_NAME}
              ${CMAKE_CURRENT_BINARY_DIR}/work/${F_NAME} ${SGDB_FUZZ_SECONDS} "${F_DICT}" ${regressions})
    math(EXPR timeout "${SGDB_FUZZ_SECONDS} + 120")
    set_tests_properties(${target} PROPERTIES LABELS fuzz TIMEOUT ${timeout})
  else()
    add_test(NAME ${target}_replay COMMAND ${target} ${regressions})
    set_tests_properties(${target}_replay PROPERTIES LABELS corpus TIMEOUT 300)
  endif()
  if(NOT TARGET sgdb_fuzzers)
    add_custom_target(sgdb_fuzzers)
  endif()
  add_dependencies(sgdb_fuzzers ${target})
endfunction()

sgdb_add_test(test_query
  sqllogic_test.cc
  query_test.cc
  baseline_test.cc
  serve_test.cc
  sql_policy_test.cc
  plan_cli_test.cc
  dsg_cli_test.cc
  cli_conventions_test.cc
  LIBS sgdb::query sgdb::storage)
# The runner reads tests/query/*.test; the extension and CLI tests run the built
# libsgdb_sqlite.so (in /usr/bin/sqlite3) and the sgdb binary as child processes.
target_compile_definitions(test_query PRIVATE
  SGDB_QUERY_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  SGDB_SQLITE_EXTENSION="$<TARGET_FILE:sgdb_sqlite>"
  SGDB_CLI="$<TARGET_FILE:sgdb>"
  SGDB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_query sgdb_sqlite sgdb)
# A sanitized libsgdb_sqlite.so loads into the (unsanitized) sqlite3 shell only
# with the sanitizer runtimes preloaded (gcc: libasan + libubsan; clang: its
# ASan runtime, which carries UBSan's handlers too).
if(SGDB_SANITIZE OR SGDB_FUZZ)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libclang_rt.asan-x86_64.so
                    OUTPUT_VARIABLE SGDB_ASAN_RT OUTPUT_STRIP_TRAILING_WHITESPACE)
    set(SGDB_SAN_PRELOAD "${SGDB_ASAN_RT}")
  else()
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE SGDB_ASAN_RT OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so
                    OUTPUT_VARIABLE SGDB_UBSAN_RT OUTPUT_STRIP_TRAILING_WHITESPACE)
    set(SGDB_SAN_PRELOAD "${SGDB_ASAN_RT}:${SGDB_UBSAN_RT}")
  endif()
  target_compile_definitions(test_query PRIVATE
    SGDB_SQLITE_PRELOAD="ASAN_OPTIONS=detect_leaks=0 LD_PRELOAD=${SGDB_SAN_PRELOAD} ")
endif()

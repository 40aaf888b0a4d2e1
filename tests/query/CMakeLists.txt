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
# sgdb shell on a pty: Ctrl-C, Tab completion, the history file.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME shell_pty
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/shell_pty_test.py
                   $<TARGET_FILE:sgdb> ${PROJECT_SOURCE_DIR}/examples/data/home/scene.1.scene_graph.json)
  set_tests_properties(shell_pty PROPERTIES TIMEOUT 120)
  if(SGDB_SANITIZE OR SGDB_FUZZ)
    # libedit keeps its line buffers until exit; the shell's own code is checked
    # for leaks by test_query's Shell cases.
    set_tests_properties(shell_pty PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
endif()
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

# Reliability: crash safety (child process killed with SIGKILL), disk full and
# read-only databases (a fault-injecting SQLite VFS), concurrent readers and
# writers (threads and processes).  The crash test takes ~a minute: LABELS
# reliability (skip with ctest -LE reliability).
find_package(Threads REQUIRED)

# The child process the crash and two-process tests start.
add_executable(sgdb_crash_writer crash_writer.cc)
target_link_libraries(sgdb_crash_writer PRIVATE sgdb::storage)
target_include_directories(sgdb_crash_writer PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(sgdb_crash_writer PRIVATE SGDB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
sgdb_target_defaults(sgdb_crash_writer)

sgdb_add_test(test_reliability_crash crash_test.cc LIBS sgdb::storage LABELS reliability)
sgdb_add_test(test_reliability_bad_inputs bad_input_test.cc LIBS sgdb::storage)
sgdb_add_test(test_reliability_faults fault_test.cc fault_vfs.cc LIBS sgdb::storage)
sgdb_add_test(test_reliability_concurrency concurrency_test.cc LIBS sgdb::storage Threads::Threads)
foreach(t test_reliability_crash test_reliability_concurrency)
  add_dependencies(${t} sgdb_crash_writer)
  target_compile_definitions(${t} PRIVATE SGDB_CRASH_WRITER="$<TARGET_FILE:sgdb_crash_writer>")
endforeach()

# Hostile clients and a soak of `sgdb serve` (issue 20): Python 3, standard
# library only, driving the real sgdb binary.  Skipped when there is no
# Python 3 interpreter.
if(TARGET sgdb)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    set(SGDB_PY_TEST_ENV "SGDB_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "SGDB_GRID_MINI=${SGDB_GRID_MINI}")
    add_test(NAME test_reliability_hostile
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/hostile_test.py
                     $<TARGET_FILE:sgdb> ${CMAKE_CURRENT_BINARY_DIR}/hostile)
    set_tests_properties(test_reliability_hostile PROPERTIES
      LABELS reliability TIMEOUT 600 ENVIRONMENT "${SGDB_PY_TEST_ENV}")
    add_test(NAME test_reliability_serve_soak
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/serve_soak.py
                     $<TARGET_FILE:sgdb> ${CMAKE_CURRENT_BINARY_DIR}/soak --clients 8 --seconds 20)
    set_tests_properties(test_reliability_serve_soak PROPERTIES
      LABELS reliability TIMEOUT 180 ENVIRONMENT "${SGDB_PY_TEST_ENV}")
  else()
    message(STATUS "no Python 3 interpreter: test_reliability_hostile and "
                   "test_reliability_serve_soak are not added")
  endif()
endif()

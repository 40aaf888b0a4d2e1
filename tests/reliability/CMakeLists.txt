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

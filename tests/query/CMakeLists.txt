sgdb_add_test(test_query
  sqllogic_test.cc
  query_test.cc
  LIBS sgdb::query sgdb::storage)
# The runner reads tests/query/*.test; the extension and CLI tests run the built
# libsgdb_sqlite.so (in /usr/bin/sqlite3) and the sgdb binary as child processes.
target_compile_definitions(test_query PRIVATE
  SGDB_QUERY_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  SGDB_SQLITE_EXTENSION="$<TARGET_FILE:sgdb_sqlite>"
  SGDB_CLI="$<TARGET_FILE:sgdb>")
add_dependencies(test_query sgdb_sqlite sgdb)

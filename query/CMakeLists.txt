# The query layer: SQL functions and table-valued functions over
# the store, SQL output/shell, Graphviz rendering; and the loadable SQLite
# extension libsgdb_sqlite.so (entry point sqlite3_sgdbsqlite_init).
add_library(sgdb_query
  functions.cc
  line_reader.cc
  sql_reader.cc
  sql_scalar.cc
  sql_policy.cc
  sql_session.cc
  serve.cc
  vtab_scene_at.cc
  vtab_edges_at.cc
  vtab_robot_at.cc
  vtab_goal_of.cc
  vtab_diff.cc
  vtab_history.cc
  shell.cc
  render.cc
  extension.cc)
add_library(sgdb::query ALIAS sgdb_query)
target_include_directories(sgdb_query PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/sgdb>)
target_link_libraries(sgdb_query PUBLIC sgdb::storage SQLite::SQLite3
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json Boost::graph)
set_target_properties(sgdb_query PROPERTIES EXPORT_NAME query OUTPUT_NAME sgdb_query)
sgdb_target_defaults(sgdb_query)

add_library(sgdb_sqlite MODULE extension.cc)
target_link_libraries(sgdb_sqlite PRIVATE sgdb_query)
set_target_properties(sgdb_sqlite PROPERTIES PREFIX "lib" OUTPUT_NAME sgdb_sqlite
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
# The module has its own copy of extension.cc (a static library's objects are
# only pulled in when referenced).  Only the entry point is exported; the
# static libraries inside stay private.
target_link_options(sgdb_sqlite PRIVATE -Wl,--exclude-libs,ALL)
sgdb_target_defaults(sgdb_sqlite)
install(TARGETS sgdb_sqlite LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})


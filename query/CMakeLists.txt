# The sgdb CLI: cli_main.cc plus every cmd_*.cc (each registers its commands).
file(GLOB SGDB_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cc)
# Commands that need the LibTorch planner.
set(SGDB_PLANNER_COMMANDS glove train eval plan bench_planner)
if(NOT SGDB_WITH_PLANNER)
  foreach(c ${SGDB_PLANNER_COMMANDS})
    list(REMOVE_ITEM SGDB_CLI_COMMANDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_${c}.cc)
  endforeach()
endif()
add_executable(sgdb cli_main.cc ${SGDB_CLI_COMMANDS})
target_compile_definitions(sgdb PRIVATE SGDB_VERSION="${PROJECT_VERSION}")
target_link_libraries(sgdb PRIVATE sgdb::engine CLI11::CLI11 nlohmann_json::nlohmann_json)
if(TARGET sgdb_storage)
  target_link_libraries(sgdb PRIVATE sgdb::storage)
endif()
if(TARGET sgdb_planner)
  target_link_libraries(sgdb PRIVATE sgdb::planner)
  target_sources(sgdb PRIVATE loop_flags.cc)
  target_compile_definitions(sgdb PRIVATE SGDB_HAVE_PLANNER=1)
endif()
target_compile_definitions(sgdb PRIVATE SGDB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
sgdb_target_defaults(sgdb)
install(TARGETS sgdb RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# ---- The query layer (issue 5): SQL functions and table-valued functions over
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

target_sources(sgdb PRIVATE bench_query.cc)
target_link_libraries(sgdb PRIVATE sgdb_query edit)

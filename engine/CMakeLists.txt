add_library(sgdb_engine
  types.cc
  grid_json.cc
  dsg_json.cc
  effects.cc
  replay.cc
  goal.cc
)
add_library(sgdb::engine ALIAS sgdb_engine)
target_include_directories(sgdb_engine PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/sgdb>)
target_link_libraries(sgdb_engine PUBLIC fmt::fmt PRIVATE nlohmann_json::nlohmann_json Boost::graph)
set_target_properties(sgdb_engine PROPERTIES EXPORT_NAME engine OUTPUT_NAME sgdb_engine)
sgdb_target_defaults(sgdb_engine)

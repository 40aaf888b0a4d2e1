# The dataset generator: scenes, tasks and their wording for training and
# evaluation (`sgdb generate`), and dataset statistics.  Depends on engine/.
add_library(sgdb_datagen
  vocabulary.cc
  template.cc
  grammar.cc
  realiser.cc
  scenes.cc
  tasks.cc
  dataset_writer.cc
  dataset_stats.cc)
add_library(sgdb::datagen ALIAS sgdb_datagen)
target_include_directories(sgdb_datagen PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/sgdb>)
target_link_libraries(sgdb_datagen PUBLIC sgdb::engine PRIVATE fmt::fmt nlohmann_json::nlohmann_json)
set_target_properties(sgdb_datagen PROPERTIES EXPORT_NAME datagen OUTPUT_NAME sgdb_datagen)
sgdb_target_defaults(sgdb_datagen)

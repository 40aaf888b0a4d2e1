# Install rules and the exported CMake package, one component per library:
#
#   find_package(sgdb REQUIRED COMPONENTS storage)        sgdb::engine, sgdb::storage
#   find_package(sgdb REQUIRED COMPONENTS storage query)  ... and sgdb::query
#   find_package(sgdb REQUIRED COMPONENTS planner)        sgdb::planner (and storage)
#   find_package(sgdb REQUIRED COMPONENTS datagen)        sgdb::datagen (and engine)
#   find_package(sgdb REQUIRED)                           every installed component
#
# Only the public headers are installed: each module's list below, kept in
# its folder under include/sgdb (#include "storage/store.h").  Every other
# header is internal to its module.  With shared libraries (the default) no
# component needs LibTorch at build time, the planner's included.
include(CMakePackageConfigHelpers)

set(SGDB_PUBLIC_HEADERS_engine types.h error.h effects.h grid_json.h dsg_json.h replay.h goal.h
    containment.h
    rng.h)
set(SGDB_PUBLIC_HEADERS_storage store.h grid_io.h schema.h sqlite.h)
set(SGDB_PUBLIC_HEADERS_query functions.h extension.h sql_session.h serve.h render.h
    sql_policy.h shell.h)
set(SGDB_PUBLIC_HEADERS_planner planner.h closed_loop.h search.h suite.h info.h glove.h
    text_encoder.h data_dir.h results.h instruction.h state_key.h closed_loop_eval.h
    goal_reader.h)
set(SGDB_PUBLIC_HEADERS_datagen generator.h realiser.h dataset_stats.h vocabulary.h)

# component -> the components it needs
set(SGDB_COMPONENT_DEPS_engine "")
set(SGDB_COMPONENT_DEPS_storage engine)
set(SGDB_COMPONENT_DEPS_query storage)
set(SGDB_COMPONENT_DEPS_planner storage)
set(SGDB_COMPONENT_DEPS_datagen engine)

set(SGDB_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/sgdb)
set(SGDB_INSTALLED_COMPONENTS)
foreach(c engine storage query planner datagen)
  if(NOT TARGET sgdb_${c})
    continue()
  endif()
  list(APPEND SGDB_INSTALLED_COMPONENTS ${c})
  install(TARGETS sgdb_${c} EXPORT sgdb_${c}_targets COMPONENT ${c}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sgdb)
  list(TRANSFORM SGDB_PUBLIC_HEADERS_${c} PREPEND ${PROJECT_SOURCE_DIR}/${c}/
       OUTPUT_VARIABLE headers)
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sgdb/${c} COMPONENT ${c})
  install(EXPORT sgdb_${c}_targets NAMESPACE sgdb:: FILE sgdb-${c}-targets.cmake
    DESTINATION ${SGDB_CMAKE_DIR} COMPONENT ${c})
endforeach()
# The generated schema header is not public; storage's headers do not include it.

# The planner's files, found through the install prefix (planner/data_dir.h).
if(TARGET sgdb_planner)
  install(FILES ${PROJECT_SOURCE_DIR}/planner/models/grid-default.pt
                ${PROJECT_SOURCE_DIR}/planner/models/grid-default.json
                ${PROJECT_SOURCE_DIR}/planner/models/goal-reader.pt
          DESTINATION ${CMAKE_INSTALL_DATADIR}/sgdb/models COMPONENT planner)
  # The GloVe cache is made by setup (./setup.sh build); installed when present.
  install(FILES ${PROJECT_SOURCE_DIR}/data/glove-100d.sgv OPTIONAL
          DESTINATION ${CMAKE_INSTALL_DATADIR}/sgdb COMPONENT planner)
endif()

set(SGDB_PACKAGE_STATIC OFF)
if(NOT BUILD_SHARED_LIBS)
  set(SGDB_PACKAGE_STATIC ON)
endif()
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/sgdbConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sgdbConfig.cmake INSTALL_DESTINATION ${SGDB_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sgdbConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sgdbConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/sgdbConfigVersion.cmake DESTINATION ${SGDB_CMAKE_DIR}
  COMPONENT engine)

# Migrations are schema/NNN_name.sql, applied in name order.
file(GLOB SGDB_SCHEMA_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/schema/[0-9][0-9][0-9]_*.sql)
list(SORT SGDB_SCHEMA_FILES)
set(SGDB_SCHEMA_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/storage/schema_sql.h)
add_custom_command(
  OUTPUT ${SGDB_SCHEMA_HEADER}
  # The file list goes as ONE argument (a ;-list would be split into several).
  COMMAND ${CMAKE_COMMAND} -DOUT=${SGDB_SCHEMA_HEADER}
          "-DFILES=$<JOIN:${SGDB_SCHEMA_FILES},$<SEMICOLON>>"
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedSql.cmake
  DEPENDS ${SGDB_SCHEMA_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedSql.cmake
  COMMENT "Embedding schema/*.sql"
  VERBATIM)

add_library(sgdb_storage
  sqlite.cc
  schema.cc
  store.cc
  grid_io.cc
  embedding_table.cc
  ${SGDB_SCHEMA_HEADER})
add_library(sgdb::storage ALIAS sgdb_storage)
target_include_directories(sgdb_storage
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/sgdb>
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(sgdb_storage PUBLIC sgdb::engine SQLite::SQLite3 PRIVATE nlohmann_json::nlohmann_json)
set_target_properties(sgdb_storage PROPERTIES EXPORT_NAME storage OUTPUT_NAME sgdb_storage)
sgdb_target_defaults(sgdb_storage)

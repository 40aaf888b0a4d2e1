# cmake -DOUT=<header> -DFILES="a.sql;b.sql" -P EmbedSql.cmake
# Writes a header with `kMigrations[]` = {name, sql} in file order.
set(content "// Generated from schema/*.sql by cmake/EmbedSql.cmake; do not edit.\n#pragma once\n#include <cstddef>\nnamespace sgdb::storage {\nstruct Migration { const char* name; const char* sql; };\ninline constexpr Migration kMigrations[] = {\n")
foreach(f ${FILES})
  file(READ ${f} sql)
  get_filename_component(name ${f} NAME_WE)
  string(APPEND content "  {\"${name}\", R\"sgdbsql(${sql})sgdbsql\"},\n")
endforeach()
string(APPEND content "};\ninline constexpr std::size_t kMigrationCount = sizeof(kMigrations) / sizeof(kMigrations[0]);\n}  // namespace sgdb::storage\n")
file(WRITE ${OUT}.tmp "${content}")
execute_process(COMMAND ${CMAKE_COMMAND} -E copy_if_different ${OUT}.tmp ${OUT})

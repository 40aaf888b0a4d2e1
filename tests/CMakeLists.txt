add_library(sgdb_test_main STATIC test_main.cc)
target_link_libraries(sgdb_test_main PUBLIC doctest::doctest)
target_compile_definitions(sgdb_test_main PUBLIC SGDB_GRID_MINI="${SGDB_GRID_MINI}"
  SGDB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# sgdb_add_test(name sources... LIBS libs...)
function(sgdb_add_test name)
  cmake_parse_arguments(T "" "" "LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE sgdb_test_main ${T_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  sgdb_target_defaults(${name})
  doctest_discover_tests(${name} ADD_LABELS 0 PROPERTIES LABELS "${T_LABELS}")
endfunction()

add_subdirectory(engine)

# Installs sgdb into a scratch prefix and builds examples/embed_store against
# it with find_package(sgdb), then runs it.
add_test(NAME install_find_package
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install_find_package PROPERTIES LABELS install TIMEOUT 600)

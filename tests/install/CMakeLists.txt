# Installs sgdb into a scratch prefix, builds examples/embed_store (storage)
# and examples/plan_loop (planner) against it with find_package(sgdb
# COMPONENTS ...), and runs them (install_test.cmake).
add_test(NAME install_find_package
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_test.cmake)
set_tests_properties(install_find_package PROPERTIES LABELS install TIMEOUT 600)

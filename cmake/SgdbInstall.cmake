# Install rules and the exported CMake package:
#   find_package(sgdb REQUIRED)  ->  sgdb::engine, sgdb::storage (, sgdb::planner)
include(CMakePackageConfigHelpers)

set(SGDB_INSTALL_TARGETS sgdb_engine sgdb_storage)
if(TARGET sgdb_planner)
  list(APPEND SGDB_INSTALL_TARGETS sgdb_planner)
endif()
if(TARGET sgdb_query)
  list(APPEND SGDB_INSTALL_TARGETS sgdb_query)
endif()

install(TARGETS ${SGDB_INSTALL_TARGETS} EXPORT sgdbTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sgdb)

# Public headers keep their module folder: #include "storage/store.h".
foreach(module engine storage planner query)
  if(TARGET sgdb_${module})
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/${module}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sgdb/${module}
      FILES_MATCHING PATTERN "*.h" PATTERN "torch_pch.h" EXCLUDE PATTERN "*_internal.h" EXCLUDE)
  endif()
endforeach()

set(SGDB_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/sgdb)
install(EXPORT sgdbTargets NAMESPACE sgdb:: DESTINATION ${SGDB_CMAKE_DIR})
set(SGDB_PACKAGE_WITH_PLANNER ${SGDB_WITH_PLANNER})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/sgdbConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sgdbConfig.cmake INSTALL_DESTINATION ${SGDB_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sgdbConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sgdbConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/sgdbConfigVersion.cmake DESTINATION ${SGDB_CMAKE_DIR})

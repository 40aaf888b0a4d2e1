cmake_minimum_required(VERSION 3.20)
project(sgdb VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(SGDB_BUILD_TESTS "Build the doctest suites" ON)
option(SGDB_WITH_PLANNER "Build the LibTorch planner (planner/)" ON)
option(SGDB_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SGDB_WERROR "Treat warnings as errors" OFF)

include(GNUInstallDirs)
include(cmake/SgdbWarnings.cmake)

find_package(SQLite3 REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS graph)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
if(SGDB_WITH_PLANNER)
  find_package(Torch REQUIRED)
endif()
if(SGDB_BUILD_TESTS)
  find_package(doctest REQUIRED)
  include(CTest)
  include(doctest)
endif()

# Where tests look for the GRID authors' shared scene (skipped when absent).
set(SGDB_GRID_MINI "${CMAKE_SOURCE_DIR}/../shared/datasets/grid-mini" CACHE PATH
    "Directory of the shared GRID scene used by tests")

add_subdirectory(schema)
add_subdirectory(engine)
add_subdirectory(storage)
if(SGDB_WITH_PLANNER)
  add_subdirectory(planner)
endif()
add_subdirectory(query)
if(SGDB_BUILD_TESTS)
  add_subdirectory(tests)
endif()

include(cmake/SgdbInstall.cmake)

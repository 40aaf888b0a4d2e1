cmake_minimum_required(VERSION 3.20)
project(sgdb VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Shared libraries by default: the program loads its planner module only when a
# command needs it (cli/planner_module.h), and an installed consumer of the
# store links no LibTorch.  OFF gives static libraries and one program.
option(BUILD_SHARED_LIBS "Build sgdb's libraries as shared libraries" ON)
option(SGDB_BUILD_TESTS "Build the doctest suites" ON)
option(SGDB_WITH_PLANNER "Build the LibTorch planner (planner/)" ON)
option(SGDB_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(SGDB_WERROR "Treat warnings as errors" OFF)
option(SGDB_BUILD_PYTHON "Build the Python package (python/; needs pybind11-dev, python3-dev)" ON)

include(GNUInstallDirs)
# Installed libraries find each other beside themselves (the program and the
# planner module set their own relative paths, cli/CMakeLists.txt), so an
# install tree works wherever it is put.
set(CMAKE_INSTALL_RPATH "$ORIGIN")
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)
include(cmake/SgdbWarnings.cmake)
include(cmake/SgdbFuzz.cmake)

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
add_subdirectory(datagen)
add_subdirectory(storage)
if(SGDB_WITH_PLANNER)
  add_subdirectory(planner)
endif()
add_subdirectory(query)
add_subdirectory(cli)
if(SGDB_BUILD_PYTHON)
  add_subdirectory(python)
endif()
add_subdirectory(examples)
if(SGDB_BUILD_TESTS)
  add_subdirectory(tests)
endif()

include(cmake/SgdbInstall.cmake)

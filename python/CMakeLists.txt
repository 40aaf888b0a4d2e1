# The Python package `sgdb` (pybind11): python/sgdb/*.py plus two extension
# modules, assembled under ${CMAKE_BINARY_DIR}/python/sgdb so that
# PYTHONPATH=build/python python3 -c "import sgdb" works from the build tree.
#
#   sgdb._core     store, episodes, worlds, SQL, GRID and DSG import/export
#                  (engine + storage + query; no LibTorch: `import sgdb` is fast)
#   sgdb._planner  the GRID planner (LibTorch), loaded on first use of
#                  sgdb.Planner
#
# `cmake --install` puts the package into SGDB_PYTHON_INSTALL_DIR (default: the
# interpreter's first site-packages directory, /usr/local/lib/python3.X/dist-packages
# on Debian), component "python".
#
# Debian's python3 (the one python3-numpy, -pytest, -networkx and -pandas are
# installed for) is preferred over another python3 earlier on PATH.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "Python package not built (needs python3-dev and pybind11-dev)")
  return()
endif()

set(SGDB_PY_DIR ${CMAKE_BINARY_DIR}/python/sgdb)
file(GLOB SGDB_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sgdb/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/sgdb/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/sgdb/py.typed)
set(SGDB_PY_COPIES)
foreach(f ${SGDB_PY_SOURCES})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${SGDB_PY_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${SGDB_PY_DIR}/${name}
    DEPENDS ${f} VERBATIM)
  list(APPEND SGDB_PY_COPIES ${SGDB_PY_DIR}/${name})
endforeach()
add_custom_target(sgdb_python_files ALL DEPENDS ${SGDB_PY_COPIES})

pybind11_add_module(sgdb_py_core MODULE NO_EXTRAS core_module.cc core_world.cc core_store.cc
  core_dsg.cc)
target_link_libraries(sgdb_py_core PRIVATE sgdb::query sgdb::storage sgdb::engine fmt::fmt
                      nlohmann_json::nlohmann_json)
set_target_properties(sgdb_py_core PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${SGDB_PY_DIR})
target_link_options(sgdb_py_core PRIVATE -Wl,--exclude-libs,ALL)
sgdb_target_defaults(sgdb_py_core)
add_dependencies(sgdb_py_core sgdb_python_files)
set(SGDB_PY_TARGETS sgdb_py_core)

if(TARGET sgdb_planner)
  pybind11_add_module(sgdb_py_planner MODULE NO_EXTRAS planner_module.cc)
  target_link_libraries(sgdb_py_planner PRIVATE sgdb::planner sgdb::storage sgdb::engine
                        fmt::fmt)
  set_target_properties(sgdb_py_planner PROPERTIES OUTPUT_NAME _planner
    LIBRARY_OUTPUT_DIRECTORY ${SGDB_PY_DIR})
  target_link_options(sgdb_py_planner PRIVATE -Wl,--exclude-libs,ALL)
  sgdb_target_defaults(sgdb_py_planner)
  list(APPEND SGDB_PY_TARGETS sgdb_py_planner)
endif()

if(NOT SGDB_PYTHON_INSTALL_DIR)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import site; print(site.getsitepackages()[0])"
    OUTPUT_VARIABLE SGDB_PYTHON_SITE OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(SGDB_PYTHON_INSTALL_DIR ${SGDB_PYTHON_SITE} CACHE PATH
      "Where `cmake --install --component python` puts the sgdb package")
endif()
# The package carries the sgdb libraries its modules link (found through
# $ORIGIN), so it works without the C++ install.
set_target_properties(${SGDB_PY_TARGETS} PROPERTIES INSTALL_RPATH "$ORIGIN")
install(TARGETS ${SGDB_PY_TARGETS} LIBRARY DESTINATION ${SGDB_PYTHON_INSTALL_DIR}/sgdb
        COMPONENT python EXCLUDE_FROM_ALL)
if(BUILD_SHARED_LIBS)
  set(SGDB_PY_LIBS sgdb_engine sgdb_storage sgdb_query)
  if(TARGET sgdb_planner)
    list(APPEND SGDB_PY_LIBS sgdb_planner)
  endif()
  install(TARGETS ${SGDB_PY_LIBS} LIBRARY DESTINATION ${SGDB_PYTHON_INSTALL_DIR}/sgdb
          COMPONENT python EXCLUDE_FROM_ALL)
endif()
install(FILES ${SGDB_PY_SOURCES} DESTINATION ${SGDB_PYTHON_INSTALL_DIR}/sgdb
        COMPONENT python EXCLUDE_FROM_ALL)
set(SGDB_PYTHON_PATH ${CMAKE_BINARY_DIR}/python PARENT_SCOPE)
set(SGDB_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)

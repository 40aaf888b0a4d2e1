# pytest suite of the Python package (python/), run by ctest with the package
# from the build tree.  Skipped (with a message) without the package or pytest.
if(NOT TARGET sgdb_py_core)
  message(STATUS "tests/python: the Python package is not built; test_python not added")
  return()
endif()
execute_process(COMMAND ${SGDB_PYTHON_EXECUTABLE} -c "import pytest"
  RESULT_VARIABLE SGDB_NO_PYTEST OUTPUT_QUIET ERROR_QUIET)
if(SGDB_NO_PYTEST)
  message(STATUS "tests/python: no pytest for ${SGDB_PYTHON_EXECUTABLE} (Debian: python3-pytest); "
                 "test_python not added")
  return()
endif()
set(SGDB_PYTEST_ENV
  "PYTHONPATH=${SGDB_PYTHON_PATH}"
  "SGDB_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "SGDB_GRID_MINI=${SGDB_GRID_MINI}"
  "PYTHONDONTWRITEBYTECODE=1")
if(TARGET sgdb)
  list(APPEND SGDB_PYTEST_ENV "SGDB_BIN=$<TARGET_FILE:sgdb>")
endif()
add_test(NAME test_python
  COMMAND ${SGDB_PYTHON_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(test_python PROPERTIES LABELS python TIMEOUT 900
  ENVIRONMENT "${SGDB_PYTEST_ENV}")

# The examples of examples/python run start to end (each exits 0, skipping
# what this machine lacks: the planner, pandas, networkx, PyTorch).
foreach(example robot_loop train_torch)
  add_test(NAME example_python_${example}
    COMMAND ${SGDB_PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/${example}.py)
  set_tests_properties(example_python_${example} PROPERTIES LABELS python TIMEOUT 300
    ENVIRONMENT "${SGDB_PYTEST_ENV}")
endforeach()
if(EXISTS ${SGDB_GRID_MINI}/scene.2.instr.json)
  add_test(NAME example_python_notebook_tour
    COMMAND ${SGDB_PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/notebook_tour.py
            ${SGDB_GRID_MINI} ${CMAKE_CURRENT_BINARY_DIR}/tour-stage.png)
  set_tests_properties(example_python_notebook_tour PROPERTIES LABELS python TIMEOUT 300
    ENVIRONMENT "${SGDB_PYTEST_ENV}")
else()
  message(STATUS "tests/python: no shared GRID scene at ${SGDB_GRID_MINI}; "
                 "example_python_notebook_tour not added")
endif()

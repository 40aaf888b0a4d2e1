# One test executable for the planner: every *_test.cc in this folder.
# SGDB_PLANNER_TESTS narrows it to some files (globs relative to this folder), e.g. while a
# neighbour's test is being written: -DSGDB_PLANNER_TESTS="text_encoder_test.cc;glove_*_test.cc".
set(SGDB_PLANNER_TESTS "*_test.cc" CACHE STRING "tests/planner sources built into test_planner")
set(SGDB_PLANNER_TEST_SOURCES)
foreach(pattern ${SGDB_PLANNER_TESTS})
  file(GLOB found CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${pattern})
  list(APPEND SGDB_PLANNER_TEST_SOURCES ${found})
endforeach()
list(REMOVE_DUPLICATES SGDB_PLANNER_TEST_SOURCES)
sgdb_add_test(test_planner ${SGDB_PLANNER_TEST_SOURCES} LIBS sgdb::planner ${TORCH_LIBRARIES})
# Tests include torch too.  Their own precompiled header: REUSE_FROM sgdb_planner is refused by
# GCC (the library is built -fPIC, executables -fPIE).
target_precompile_headers(test_planner PRIVATE ${PROJECT_SOURCE_DIR}/planner/torch_pch.h)

# The hand-written out-of-distribution suite (tests/data/ood) stays valid:
# every task's reference solution reaches its goal under the store's updater.
if(TARGET sgdb)
  file(GLOB SGDB_OOD_SUITES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/data/ood/*.tasks.json)
  add_test(NAME ood_suite_replay
    COMMAND $<TARGET_FILE:sgdb> eval --suite ${SGDB_OOD_SUITES} --replay --quiet)
  set_tests_properties(ood_suite_replay PROPERTIES ENVIRONMENT "SGDB_GRID_MINI=${SGDB_GRID_MINI}")
endif()

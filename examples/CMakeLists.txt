# In-tree examples (examples/embed_store is a separate project that uses the
# installed package; see tests/install).
if(TARGET sgdb_planner AND TARGET sgdb_query)
  add_executable(sgdb_example_plan_loop plan_loop/main.cc)
  target_link_libraries(sgdb_example_plan_loop PRIVATE sgdb::planner sgdb::storage sgdb::query)
  target_compile_definitions(sgdb_example_plan_loop PRIVATE SGDB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  sgdb_target_defaults(sgdb_example_plan_loop)
endif()
if(TARGET sgdb_example_plan_loop AND SGDB_BUILD_TESTS)
  # The example plans the campus demo with the shipped model and reads the result back by SQL.
  add_test(NAME example_plan_loop
           COMMAND sh -c "rm -f plan_loop.db* && $<TARGET_FILE:sgdb_example_plan_loop> plan_loop.db"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(example_plan_loop PROPERTIES
    PASS_REGULAR_EXPRESSION "the yellow box is now in: meeting room" LABELS example)
endif()

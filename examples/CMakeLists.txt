# In-tree examples.  examples/embed_store (the store) and examples/plan_loop
# (the planner) are also projects of their own, built by tests/install against
# the installed package.
if(TARGET sgdb_planner AND TARGET sgdb_query)
  add_subdirectory(plan_loop)
  sgdb_target_defaults(plan_loop)
endif()
if(TARGET plan_loop AND SGDB_BUILD_TESTS)
  # The example plans the campus demo with the shipped model and reads the result back by SQL.
  add_test(NAME example_plan_loop
           COMMAND sh -c "rm -f plan_loop.db* && $<TARGET_FILE:plan_loop> ${PROJECT_SOURCE_DIR}/examples/data/campus/scene.1.scene_graph.json plan_loop.db"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(example_plan_loop PROPERTIES
    PASS_REGULAR_EXPRESSION "the yellow box is now in: meeting room" LABELS example)
endif()

sgdb_add_test(test_engine
  types_test.cc
  grid_json_test.cc
  effects_test.cc
  replay_test.cc
  goal_test.cc
  dsg_test.cc
  LIBS sgdb::engine)

sgdb_add_test(test_generator
  generator_test.cc
  realiser_test.cc
  LIBS sgdb::datagen)

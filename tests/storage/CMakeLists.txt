sgdb_add_test(test_storage
  store_test.cc
  grid_io_test.cc
  LIBS sgdb::storage)

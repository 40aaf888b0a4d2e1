# One fuzz target per file; see cmake/SgdbFuzz.cmake and tests/fuzz/fuzz_util.h.
# To add one: write fuzz_<name>.cc (seeds + LLVMFuzzerTestOneInput) and add
# a line here.  Targets that need the SQL layer link sgdb_query when it exists.
set(dict_json ${CMAKE_CURRENT_SOURCE_DIR}/grid_json.dict)
set(dict_subtask ${CMAKE_CURRENT_SOURCE_DIR}/subtask.dict)

sgdb_add_fuzzer(NAME grid_json SOURCE fuzz_grid_json.cc LIBS sgdb::engine DICT ${dict_json})
sgdb_add_fuzzer(NAME subtask SOURCE fuzz_subtask.cc LIBS sgdb::engine DICT ${dict_subtask})
sgdb_add_fuzzer(NAME store_apply SOURCE fuzz_store_apply.cc LIBS sgdb::storage
                DICT ${dict_subtask})
sgdb_add_fuzzer(NAME store_scene SOURCE fuzz_store_scene.cc LIBS sgdb::storage
                DICT ${dict_json})
if(TARGET sgdb_query)
  sgdb_add_fuzzer(NAME serve SOURCE fuzz_serve.cc LIBS sgdb::query nlohmann_json::nlohmann_json)
  sgdb_add_fuzzer(NAME sql_args SOURCE fuzz_sql_args.cc LIBS sgdb::query)
  sgdb_add_fuzzer(NAME serve_framing SOURCE fuzz_serve_framing.cc LIBS sgdb::query)
  sgdb_add_fuzzer(NAME sql_policy SOURCE fuzz_sql_policy.cc LIBS sgdb::query sgdb::storage)
endif()

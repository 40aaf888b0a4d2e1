add_executable(sgdb cli_main.cc)
target_link_libraries(sgdb PRIVATE sgdb::engine CLI11::CLI11 nlohmann_json::nlohmann_json)
sgdb_target_defaults(sgdb)
install(TARGETS sgdb RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The sgdb command-line program: main.cc plus every cmd_*.cc (each registers
# its commands, cli/registry.h).  The commands that need LibTorch are built
# into the planner module libsgdb_cli_planner.so, loaded by the program only
# when one of them runs (cli/planner_module.h); with static libraries they are
# linked into the program instead.
set(SGDB_CLI_PLANNER_SOURCES cmd_plan.cc cmd_train.cc cmd_eval.cc cmd_glove.cc
    cmd_bench_planner.cc loop_flags.cc planner_services.cc results_json.cc)
file(GLOB SGDB_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cc)
foreach(f ${SGDB_CLI_PLANNER_SOURCES})
  list(REMOVE_ITEM SGDB_CLI_COMMANDS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
endforeach()

add_executable(sgdb main.cc planner_module.cc progress.cc bench_query.cc ${SGDB_CLI_COMMANDS})
target_compile_definitions(sgdb PRIVATE SGDB_VERSION="${PROJECT_VERSION}"
  SGDB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(sgdb PRIVATE sgdb::engine sgdb::storage sgdb::datagen sgdb::query edit
  CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
sgdb_target_defaults(sgdb)
file(RELATIVE_PATH SGDB_LIBDIR_FROM_BIN ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
set_target_properties(sgdb PROPERTIES INSTALL_RPATH "$ORIGIN/${SGDB_LIBDIR_FROM_BIN}")
install(TARGETS sgdb RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)

if(TARGET sgdb_planner)
  target_compile_definitions(sgdb PRIVATE SGDB_HAVE_PLANNER=1)
  if(BUILD_SHARED_LIBS)
    # The module resolves the program's registries (commands, benchmarks) and
    # helpers against the program itself.
    set_target_properties(sgdb PROPERTIES ENABLE_EXPORTS ON)
    add_library(sgdb_cli_planner MODULE ${SGDB_CLI_PLANNER_SOURCES})
    target_link_libraries(sgdb_cli_planner PRIVATE sgdb sgdb::planner sgdb::datagen sgdb::query
      sgdb::storage CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
    target_compile_definitions(sgdb_cli_planner PRIVATE SGDB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    set_target_properties(sgdb_cli_planner PROPERTIES PREFIX "lib" INSTALL_RPATH "$ORIGIN/..")
    sgdb_target_defaults(sgdb_cli_planner)
    file(RELATIVE_PATH SGDB_PLANNER_MODULE_FROM_BIN ${CMAKE_INSTALL_FULL_BINDIR}
         ${CMAKE_INSTALL_FULL_LIBDIR}/sgdb/libsgdb_cli_planner.so)
    target_compile_definitions(sgdb PRIVATE
      SGDB_PLANNER_MODULE_FROM_BIN="${SGDB_PLANNER_MODULE_FROM_BIN}")
    install(TARGETS sgdb_cli_planner LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/sgdb COMPONENT cli)
  else()
    target_sources(sgdb PRIVATE ${SGDB_CLI_PLANNER_SOURCES})
    target_link_libraries(sgdb PRIVATE sgdb::planner)
    target_compile_definitions(sgdb PRIVATE SGDB_PLANNER_BUILTIN=1)
  endif()
endif()

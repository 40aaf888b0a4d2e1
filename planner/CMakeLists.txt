# The GRID planner (LibTorch).  Every planner/*.cc is part of sgdb_planner.
# LibTorch stays inside this module: public headers of planner/ must not
# include torch (they are included by query/ and the CLI); sources use the
# precompiled header planner/torch_pch.h.
file(GLOB SGDB_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(sgdb_planner ${SGDB_PLANNER_SOURCES})
add_library(sgdb::planner ALIAS sgdb_planner)
target_include_directories(sgdb_planner PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/sgdb>)
target_link_libraries(sgdb_planner PUBLIC sgdb::engine PRIVATE ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json)
if(TARGET sgdb_storage)
  target_link_libraries(sgdb_planner PUBLIC sgdb::storage)
endif()
target_precompile_headers(sgdb_planner PRIVATE torch_pch.h)
# Where the shipped model and the GloVe cache are (planner/data_dir.h): in a
# build tree, the source checkout; installed, <prefix>/share/sgdb relative to
# the library.
file(RELATIVE_PATH SGDB_DATA_FROM_LIBDIR ${CMAKE_INSTALL_FULL_LIBDIR}
     ${CMAKE_INSTALL_FULL_DATADIR}/sgdb)
target_compile_definitions(sgdb_planner PRIVATE
  SGDB_BUILD_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  SGDB_BUILD_MODELS_DIR="${PROJECT_SOURCE_DIR}/planner/models"
  SGDB_DATA_FROM_LIBDIR="${SGDB_DATA_FROM_LIBDIR}")
set_target_properties(sgdb_planner PROPERTIES EXPORT_NAME planner OUTPUT_NAME sgdb_planner)
sgdb_target_defaults(sgdb_planner)
target_link_libraries(sgdb_planner PRIVATE ${CMAKE_DL_LIBS})

# Installs sgdb into a scratch prefix, then builds two consumers against it
# with find_package(sgdb COMPONENTS ...), each with Torch made unfindable:
#   examples/embed_store  COMPONENTS storage          (the store alone)
#   examples/plan_loop    COMPONENTS planner query    (the planner)
# and runs them.  The planner consumer must find the shipped model in the
# install prefix (share/sgdb), not in the source tree.  Also checked: only
# public headers are installed, and each one's project includes are installed
# too; the storage consumer links no LibTorch.
file(REMOVE_RECURSE ${WORK_DIR})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed: ${ARGN}\n${out}\n${err}")
  endif()
  set(LAST_OUTPUT "${out}" PARENT_SCOPE)
endfunction()
set(P ${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${P})

# Installed headers: none internal, none that includes a header not installed.
file(GLOB_RECURSE headers RELATIVE ${P}/include/sgdb ${P}/include/sgdb/*.h)
if(NOT headers)
  message(FATAL_ERROR "no headers installed under ${P}/include/sgdb")
endif()
foreach(h ${headers})
  file(STRINGS ${P}/include/sgdb/${h} lines REGEX "^#include \"")
  foreach(l ${lines})
    string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" inc "${l}")
    if(NOT EXISTS ${P}/include/sgdb/${inc})
      message(FATAL_ERROR "installed header ${h} includes ${inc}, which is not installed")
    endif()
  endforeach()
  file(STRINGS ${P}/include/sgdb/${h} torch REGEX "^#include <(torch|ATen)/")
  if(torch)
    message(FATAL_ERROR "installed header ${h} includes LibTorch: ${torch}")
  endif()
endforeach()

# One way to tell: a module header not installed says "Internal to <module>/"
# on its first line, and an installed one does not.
# (Only the modules this build installs: without the planner, none of planner/.)
foreach(m engine storage query planner datagen)
  if(NOT IS_DIRECTORY ${P}/include/sgdb/${m})
    continue()
  endif()
  file(GLOB module_headers RELATIVE ${SOURCE_DIR} ${SOURCE_DIR}/${m}/*.h)
  foreach(h ${module_headers})
    file(STRINGS ${SOURCE_DIR}/${h} first LIMIT_COUNT 1)
    string(FIND "${first}" "// Internal to ${m}/" marked)
    if(EXISTS ${P}/include/sgdb/${h} AND marked EQUAL 0)
      message(FATAL_ERROR "${h} is installed but says it is internal")
    elseif(NOT EXISTS ${P}/include/sgdb/${h} AND NOT marked EQUAL 0)
      message(FATAL_ERROR "${h} is not installed: its first line must say \"// Internal to ${m}/\"")
    endif()
  endforeach()
endforeach()

set(no_torch -DCMAKE_DISABLE_FIND_PACKAGE_Torch=ON -DCMAKE_PREFIX_PATH=${P}
    -DCMAKE_BUILD_TYPE=Release)
# The store alone.
run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/embed_store -B ${WORK_DIR}/embed ${no_torch})
run(${CMAKE_COMMAND} --build ${WORK_DIR}/embed)
run(${WORK_DIR}/embed/embed_store ${SOURCE_DIR}/examples/data/home/scene.1.scene_graph.json)
if(NOT LAST_OUTPUT MATCHES "stage 4: teacup on kitchen table")
  message(FATAL_ERROR "embed_store: unexpected output:\n${LAST_OUTPUT}")
endif()
run(ldd ${WORK_DIR}/embed/embed_store)
if(LAST_OUTPUT MATCHES "libtorch|libc10")
  message(FATAL_ERROR "the storage-only consumer loads LibTorch:\n${LAST_OUTPUT}")
endif()

# The planner, when it was built and installed.
if(EXISTS ${P}/lib/cmake/sgdb/sgdb-planner-targets.cmake OR
   EXISTS ${P}/${LIBDIR}/cmake/sgdb/sgdb-planner-targets.cmake)
  run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/plan_loop -B ${WORK_DIR}/plan ${no_torch})
  run(${CMAKE_COMMAND} --build ${WORK_DIR}/plan)
  # No SGDB_DATA_DIR, no SGDB_GLOVE: what the install holds.
  execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=SGDB_DATA_DIR --unset=SGDB_GLOVE
                  ${WORK_DIR}/plan/plan_loop ${SOURCE_DIR}/examples/data/campus/scene.1.scene_graph.json
                  ${WORK_DIR}/plan.db
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "the yellow box is now in: meeting room")
    message(FATAL_ERROR "plan_loop (installed) failed (${rc}):\n${out}\n${err}")
  endif()
  string(REGEX MATCH "model: ([^\n]*)" m "${out}")
  file(REAL_PATH ${P} real_prefix)
  string(FIND "${CMAKE_MATCH_1}" "${real_prefix}/" at)
  if(NOT at EQUAL 0)
    message(FATAL_ERROR "the installed planner read its model from ${CMAKE_MATCH_1}, not from ${P}")
  endif()
  # The installed program runs a planner command through its module.
  run(${P}/bin/sgdb plan --help)
  if(NOT LAST_OUTPUT MATCHES "INSTRUCTION")
    message(FATAL_ERROR "installed sgdb plan --help:\n${LAST_OUTPUT}")
  endif()
endif()
message(STATUS "install: storage and planner consumers built and ran against ${P}")

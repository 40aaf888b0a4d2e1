# Embedding the planner: a separate CMake project that uses an installed sgdb
# (tests/install builds it so) or, from examples/CMakeLists.txt, the build tree.
#   cmake --install build --prefix /tmp/sgdb-prefix
#   cmake -S examples/plan_loop -B /tmp/plan -DCMAKE_PREFIX_PATH=/tmp/sgdb-prefix
#   cmake --build /tmp/plan
#   /tmp/plan/plan_loop examples/data/campus/scene.1.scene_graph.json /tmp/plan.db
cmake_minimum_required(VERSION 3.20)
project(plan_loop LANGUAGES CXX)
if(NOT TARGET sgdb::planner)
  set(CMAKE_CXX_STANDARD 20)
  find_package(sgdb REQUIRED COMPONENTS planner query)
endif()
add_executable(plan_loop main.cc)
target_link_libraries(plan_loop PRIVATE sgdb::planner sgdb::storage sgdb::query)

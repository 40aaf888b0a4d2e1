# A separate CMake project that uses an installed sgdb:
#   cmake --install build --prefix /tmp/sgdb-prefix
#   cmake -S examples/embed_store -B /tmp/embed -DCMAKE_PREFIX_PATH=/tmp/sgdb-prefix
#   cmake --build /tmp/embed && /tmp/embed/embed_store examples/data/home/scene.1.scene_graph.json
cmake_minimum_required(VERSION 3.20)
project(embed_store LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
# The store alone: no LibTorch is looked for.
find_package(sgdb REQUIRED COMPONENTS storage)
add_executable(embed_store main.cc)
target_link_libraries(embed_store PRIVATE sgdb::storage)

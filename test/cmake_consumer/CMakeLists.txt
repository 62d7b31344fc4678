# A project outside hyperrl that uses its installed CMake package (docs/cmake_package.md); built and
# run by test/cmake_consumer.sh against `cmake --install build --prefix P`.
cmake_minimum_required(VERSION 3.20)
project(hyperrl_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(hyperrl 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE hyperrl::sim hyperrl::nn)
target_compile_definitions(consumer PRIVATE HYPERRL_DATA="${hyperrl_DATA_DIR}")

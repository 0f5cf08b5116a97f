# A tiny project that uses an installed aerom (tests/install_consumer.sh builds it).
cmake_minimum_required(VERSION 3.18)
project(aerom_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(aerom 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE aerom::planning)

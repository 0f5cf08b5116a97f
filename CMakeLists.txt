cmake_minimum_required(VERSION 3.18)
project(aerom VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(AEROM_BUILD_TESTS "Build the tests" ON)
option(AEROM_BUILD_BENCHMARKS "Build the benchmarks" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(NLopt 2.7 REQUIRED)

# Warnings and code-generation options of aerom's own targets. -fno-math-errno: nothing in aerom
# reads errno after a math call, and it lets the compiler fuse sin/cos into sincos and inline sqrt.
add_library(aerom_warnings INTERFACE)
target_compile_options(aerom_warnings INTERFACE -Wall -Wextra -fno-math-errno)

if(AEROM_BUILD_TESTS)
  enable_testing()
endif()

# Data flows one way: kinematics -> integrators -> cost -> search -> refine -> planning -> apps, python.
add_subdirectory(kinematics)
add_subdirectory(integrators)
add_subdirectory(cost)
add_subdirectory(search)
add_subdirectory(refine)
add_subdirectory(planning)
add_subdirectory(apps)
add_subdirectory(python)

if(AEROM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(AEROM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

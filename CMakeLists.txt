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
option(AEROM_BUILD_PYTHON "Build the Python module (needs Debian's python3-pybind11)" ON)
option(AEROM_FUZZ "Build the libFuzzer harnesses (clang; scripts/fuzz.sh)" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(tinyxml2 REQUIRED)  # the URDF pre-scan (kinematics/src/urdf.cpp)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(NLopt 2.7 REQUIRED)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
find_package(GLPK 4.60 REQUIRED)  # the joint limits' linear programs (refine/limit_scale.hpp); cmake/FindGLPK.cmake
find_package(Boost 1.74 REQUIRED)  # Boost.Math brent_find_minima (header-only): torque extrema (cost/dynamics.hpp)
find_package(fcl 0.7 REQUIRED)  # signed distances of the collision checks (collision/)
find_package(assimp REQUIRED)   # collision meshes read for their convex hull (collision/)
find_package(Qhull REQUIRED)    # the convex hull of a collision mesh (collision/)
find_package(Pagmo QUIET)  # optional: the pagmo-* search algorithms

# Warnings and code-generation options of aerom's own targets. -fno-math-errno: nothing in aerom
# reads errno after a math call, and it lets the compiler fuse sin/cos into sincos and inline sqrt.
add_library(aerom_warnings INTERFACE)
target_compile_options(aerom_warnings INTERFACE -Wall -Wextra -fno-math-errno)

include(GNUInstallDirs)

if(AEROM_BUILD_TESTS)
  enable_testing()
endif()

# Data flows one way: kinematics -> collision -> integrators -> cost -> search -> refine -> planning
# -> apps, python.
add_subdirectory(kinematics)
add_subdirectory(collision)
add_subdirectory(integrators)
add_subdirectory(cost)
add_subdirectory(search)
add_subdirectory(refine)
add_subdirectory(planning)
add_subdirectory(apps)
if(AEROM_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(AEROM_FUZZ)
  add_subdirectory(fuzz)
endif()

# Install and export: find_package(aerom 0.1 REQUIRED) then target_link_libraries(app aerom::planning).
install(TARGETS aerom_kinematics aerom_collision aerom_integrators aerom_cost aerom_search aerom_refine aerom_planning
  EXPORT aeromTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(layer kinematics collision integrators cost search refine planning)
  install(DIRECTORY ${layer}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
install(TARGETS aerom RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(AEROM_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/aerom)
install(EXPORT aeromTargets NAMESPACE aerom:: DESTINATION ${AEROM_CMAKE_DIR})
include(CMakePackageConfigHelpers)
set(AEROM_WITH_PAGMO ${Pagmo_FOUND})
configure_package_config_file(cmake/aeromConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/aeromConfig.cmake
  INSTALL_DESTINATION ${AEROM_CMAKE_DIR})
# 0.x: a minor version may break the API, so only the same minor version is compatible.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/aeromConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/aeromConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/aeromConfigVersion.cmake cmake/FindGLPK.cmake
  DESTINATION ${AEROM_CMAKE_DIR})

if(AEROM_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(AEROM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per module, named after it.
function(aerom_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main aerom_warnings)
  target_compile_definitions(${name} PRIVATE
    AEROM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    AEROM_EXECUTABLE="$<TARGET_FILE:aerom>")
  add_dependencies(${name} aerom)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

aerom_test(test_kinematics aerom::kinematics Ceres::ceres)
aerom_test(test_collision aerom::collision)
aerom_test(test_integrators aerom::integrators Ceres::ceres)
aerom_test(test_cli aerom::kinematics nlohmann_json::nlohmann_json)
aerom_test(test_cost aerom::cost)
aerom_test(test_search aerom::search)
aerom_test(test_refine aerom::refine nlohmann_json::nlohmann_json)
aerom_test(test_planning aerom::planning)

# find_package(aerom) from an install into a temporary prefix (the consumer compiles aerom's
# headers, about half a minute).
add_test(NAME install_consumer COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_consumer PROPERTIES TIMEOUT 300)

# scripts/plot_case.py on a fixed-base and a free-base plan (matplotlib from Debian).
add_test(NAME plot_case COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plot_case_test.sh $<TARGET_FILE:aerom> ${PROJECT_SOURCE_DIR})
set_tests_properties(plot_case PROPERTIES TIMEOUT 120)

# The written trajectory of a robot unlike the examples against this script's own URDF reading:
# momentum, end effector and torques (numpy from Debian).
add_test(NAME independent_physics COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/independent_physics.py
         $<TARGET_FILE:aerom> ${PROJECT_SOURCE_DIR})
set_tests_properties(independent_physics PROPERTIES TIMEOUT 120)

add_executable(aerom
  aerom/main.cpp
  aerom/io.cpp
  aerom/cmd_robot.cpp
  aerom/cmd_simulate.cpp
  aerom/cmd_search_bench.cpp
  aerom/trajectory_file.cpp
  aerom/reports.cpp)
target_link_libraries(aerom PRIVATE aerom::kinematics aerom::integrators aerom::cost aerom::search CLI11::CLI11
  nlohmann_json::nlohmann_json aerom_warnings)

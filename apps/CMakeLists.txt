add_executable(aerom
  aerom/main.cpp
  aerom/io.cpp
  aerom/cmd_robot.cpp
  aerom/cmd_simulate.cpp
  aerom/cmd_search_bench.cpp
  aerom/cmd_plan.cpp
  aerom/cmd_sensitivity.cpp
  )
target_link_libraries(aerom PRIVATE aerom::planning CLI11::CLI11
  nlohmann_json::nlohmann_json aerom_warnings)

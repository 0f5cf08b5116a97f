# The planning layer: case files, the plan report, trajectory files (aerom/planning.hpp).
add_library(aerom_planning src/case_file.cpp src/analysis.cpp src/plan_report.cpp src/end_effector.cpp src/reports.cpp src/trajectory_file.cpp src/output_dir.cpp)
add_library(aerom::planning ALIAS aerom_planning)
target_include_directories(aerom_planning PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(aerom_planning PROPERTIES EXPORT_NAME planning)
target_compile_definitions(aerom_planning PRIVATE AEROM_VERSION="${PROJECT_VERSION}")
target_link_libraries(aerom_planning PUBLIC aerom::refine nlohmann_json::nlohmann_json PRIVATE yaml-cpp $<BUILD_INTERFACE:aerom_warnings>)

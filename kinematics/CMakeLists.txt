add_library(aerom_kinematics src/urdf.cpp src/robot_model.cpp src/geometry.cpp)
add_library(aerom::kinematics ALIAS aerom_kinematics)
target_include_directories(aerom_kinematics PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(aerom_kinematics PROPERTIES EXPORT_NAME kinematics)
target_link_libraries(aerom_kinematics PUBLIC Eigen3::Eigen PRIVATE ${urdfdom_LIBRARIES} tinyxml2::tinyxml2
  $<BUILD_INTERFACE:aerom_warnings>)
target_include_directories(aerom_kinematics PRIVATE ${urdfdom_INCLUDE_DIRS})

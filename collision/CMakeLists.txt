add_library(aerom_collision src/collision.cpp)
add_library(aerom::collision ALIAS aerom_collision)
target_include_directories(aerom_collision PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(aerom_collision PROPERTIES EXPORT_NAME collision)
target_link_libraries(aerom_collision PUBLIC aerom::kinematics PRIVATE fcl assimp::assimp Qhull::qhullcpp Qhull::qhull_r $<BUILD_INTERFACE:aerom_warnings>)

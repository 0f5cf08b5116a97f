add_library(aerom_integrators src/bezier.cpp src/base_pose.cpp src/cvode_support.cpp)
add_library(aerom::integrators ALIAS aerom_integrators)
target_include_directories(aerom_integrators PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(aerom_integrators PROPERTIES EXPORT_NAME integrators)
target_link_libraries(aerom_integrators
  PUBLIC aerom::kinematics
  PRIVATE Ceres::ceres SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared $<BUILD_INTERFACE:aerom_warnings>)

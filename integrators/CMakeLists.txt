add_library(aerom_integrators src/bezier.cpp src/base_pose.cpp src/cvode_support.cpp)
add_library(aerom::integrators ALIAS aerom_integrators)
target_include_directories(aerom_integrators PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aerom_integrators
  PUBLIC aerom::kinematics
  PRIVATE Ceres::ceres SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunmatrixdense_shared SUNDIALS::sunlinsoldense_shared aerom_warnings)

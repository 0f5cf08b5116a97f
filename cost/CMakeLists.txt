add_library(aerom_cost src/cost_double.cpp src/cost_jet.cpp src/cost_jacobian.cpp src/sensitivity.cpp src/dynamics.cpp)
add_library(aerom::cost ALIAS aerom_cost)
target_include_directories(aerom_cost PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(aerom_cost PROPERTIES EXPORT_NAME cost)
target_link_libraries(aerom_cost PUBLIC aerom::integrators aerom::collision Ceres::ceres
  PRIVATE SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared $<BUILD_INTERFACE:aerom_warnings>
          $<BUILD_INTERFACE:Boost::headers>)  # header-only, in dynamics.cpp alone: no install dependency

add_library(aerom_cost src/cost_double.cpp src/cost_jet.cpp src/cost_jacobian.cpp src/sensitivity.cpp)
add_library(aerom::cost ALIAS aerom_cost)
target_include_directories(aerom_cost PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aerom_cost PUBLIC aerom::integrators Ceres::ceres
  PRIVATE SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared aerom_warnings)

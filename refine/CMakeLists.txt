add_library(aerom_refine src/refine.cpp src/limit_scale.cpp)
add_library(aerom::refine ALIAS aerom_refine)
target_include_directories(aerom_refine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(aerom_refine PROPERTIES EXPORT_NAME refine)
target_link_libraries(aerom_refine PUBLIC aerom::cost aerom::search Ceres::ceres PRIVATE NLopt::nlopt GLPK::GLPK $<BUILD_INTERFACE:aerom_warnings>
  $<BUILD_INTERFACE:Boost::headers>)  # header-only: Brent on the distance windows

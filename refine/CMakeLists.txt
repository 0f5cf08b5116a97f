add_library(aerom_refine src/refine.cpp)
add_library(aerom::refine ALIAS aerom_refine)
target_include_directories(aerom_refine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(aerom_refine PUBLIC aerom::cost aerom::search Ceres::ceres PRIVATE NLopt::nlopt aerom_warnings)

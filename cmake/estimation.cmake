# ROS-free state estimation: wall localisation, ground height and structure, slack
# detection, drum radii, the state estimator.
file(GLOB CDPR_ESTIMATION_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/estimation/*.cpp)
add_library(cdpr_estimation ${CDPR_ESTIMATION_SOURCES})
target_include_directories(cdpr_estimation PUBLIC ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(cdpr_estimation PUBLIC cdpr_core)

cdpr_add_unit_tests(estimation cdpr_estimation cdpr_sim cdpr_core)

cdpr_add_benchmark(state_benchmark cdpr_estimation cdpr_core)

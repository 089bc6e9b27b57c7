# ROS-free estimators: wall localisation, ground height and structure, slack detection,
# drum radii, the state estimator. Every source of src/estimation/ goes into one library.
file(GLOB CDPR_ESTIMATION_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/estimation/*.cpp)
add_library(cdpr_estimation ${CDPR_ESTIMATION_SOURCES})
target_include_directories(cdpr_estimation PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(cdpr_estimation PUBLIC cdpr_core)

cdpr_add_unit_tests(estimation cdpr_estimation cdpr_sim cdpr_core)

# The structure model accumulates the vertical lidar's points in a PCL cloud (voxel filter,
# PCD files): only the PCL components it needs.
find_package(PCL REQUIRED COMPONENTS common filters io)
target_include_directories(cdpr_estimation SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_definitions(cdpr_estimation PUBLIC ${PCL_DEFINITIONS})
target_link_libraries(cdpr_estimation PUBLIC ${PCL_COMMON_LIBRARIES} ${PCL_FILTERS_LIBRARIES}
  ${PCL_IO_LIBRARIES})

cdpr_add_benchmark(estimation_benchmark cdpr_estimation cdpr_sim cdpr_core)
cdpr_add_benchmark(state_benchmark cdpr_estimation cdpr_core)

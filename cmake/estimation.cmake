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

# JSON-lines command line access to the estimators (like cdpr_kinematics).
add_executable(cdpr_estimate ${PROJECT_SOURCE_DIR}/src/tools/cdpr_estimate.cpp)
target_link_libraries(cdpr_estimate cdpr_estimation cdpr_core nlohmann_json::nlohmann_json
  Boost::program_options)
set_target_properties(cdpr_estimate PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS cdpr_estimate RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
if(TARGET test_estimation_cli)
  target_link_libraries(test_estimation_cli nlohmann_json::nlohmann_json)
  target_compile_definitions(test_estimation_cli PRIVATE
    CDPR_ESTIMATE_CLI="${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}/cdpr_estimate")
  add_dependencies(test_estimation_cli cdpr_estimate)
endif()

cdpr_add_benchmark(estimation_benchmark cdpr_estimation cdpr_sim cdpr_core)
cdpr_add_benchmark(state_benchmark cdpr_estimation cdpr_core)

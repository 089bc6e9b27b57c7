# ROS-free control core: trajectory, velocity controller, print state machine, safety.
file(GLOB CDPR_CONTROL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/control/*.cpp)
add_library(cdpr_control ${CDPR_CONTROL_SOURCES})
target_include_directories(cdpr_control PUBLIC ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(cdpr_control PUBLIC cdpr_core)
install(TARGETS cdpr_control
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

cdpr_add_unit_tests(control cdpr_control cdpr_core)
if(TARGET test_control_trajectory)
  target_link_libraries(test_control_trajectory nlohmann_json::nlohmann_json)
endif()

cdpr_add_benchmark(trajectory_benchmark cdpr_control cdpr_core)

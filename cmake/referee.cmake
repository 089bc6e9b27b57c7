# ROS-free referee of the simulated machine: scores a run against the simulator's ground truth
# (the main job's summary). Depends on the controller's trajectory, never the other way.
file(GLOB CDPR_REFEREE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/referee/*.cpp)
add_library(cdpr_referee ${CDPR_REFEREE_SOURCES})
target_include_directories(cdpr_referee PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(cdpr_referee PUBLIC cdpr_control cdpr_core)

cdpr_add_unit_tests(referee cdpr_referee cdpr_control cdpr_core)
install(TARGETS cdpr_referee
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

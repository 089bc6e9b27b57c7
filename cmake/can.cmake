# ROS-free CAN layer: SocketCAN / virtual bus transports, CANopen + CiA 402 codec,
# the winch master and the virtual bus hub; plus the hub, drive simulator and latency
# measurement programs (the simulated drives themselves are in cdpr_sim).
file(GLOB CDPR_CAN_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/can/*.cpp)
add_library(cdpr_can ${CDPR_CAN_SOURCES})
target_include_directories(cdpr_can PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(cdpr_can PUBLIC cdpr_core Threads::Threads)

foreach(tool cdpr_can_hub cdpr_drive_sim cdpr_can_latency)
  add_executable(${tool} ${PROJECT_SOURCE_DIR}/src/tools/${tool}.cpp)
  target_link_libraries(${tool} cdpr_can cdpr_core Threads::Threads)
  if(NOT tool STREQUAL cdpr_can_hub)
    target_link_libraries(${tool} cdpr_sim)  # the simulated drives
  endif()
  # rosrun/roslaunch look for executables in the package's devel lib directory.
  set_target_properties(${tool} PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
  install(TARGETS ${tool} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()
install(TARGETS cdpr_can
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# The master's tests run it against the simulated drives.
cdpr_add_unit_tests(can cdpr_sim cdpr_can cdpr_core)

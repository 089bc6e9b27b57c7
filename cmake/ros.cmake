# ROS layer. Conventions, so that areas never edit each other's files:
#  - src/ros/*.cpp          -> library cdpr_ros (message <-> core conversions, parameters)
#  - src/nodes/<name>.cpp   -> executable <name> (one small file per node)
#  - test/rostest/<name>.test with test/rostest/<name>.cpp -> rostest with a gtest node
#  - test/rostest/<name>.test alone                        -> plain rostest
set(CDPR_AREA_LIBS cdpr_core)
foreach(lib cdpr_can cdpr_sim cdpr_estimation cdpr_control cdpr_referee)
  if(TARGET ${lib})
    list(APPEND CDPR_AREA_LIBS ${lib})
  endif()
endforeach()

file(GLOB CDPR_ROS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/*.cpp)
if(CDPR_ROS_SOURCES)
  add_library(cdpr_ros ${CDPR_ROS_SOURCES})
  # The only library that sees ROS and the generated messages; it passes them on.
  target_include_directories(cdpr_ros PUBLIC ${PROJECT_SOURCE_DIR}/include)
  target_include_directories(cdpr_ros SYSTEM PUBLIC ${CDPR_ROS_INCLUDE_DIRS})
  target_link_libraries(cdpr_ros PUBLIC ${CDPR_AREA_LIBS} ${catkin_LIBRARIES})
  add_dependencies(cdpr_ros ${${PROJECT_NAME}_EXPORTED_TARGETS} ${catkin_EXPORTED_TARGETS})
  list(APPEND CDPR_AREA_LIBS cdpr_ros)
endif()

# Unit tests of the conversions: test/unit/test_ros_<name>.cpp (messages generated first).
cdpr_add_unit_tests(ros ${CDPR_AREA_LIBS} ${catkin_LIBRARIES})
if(CATKIN_ENABLE_TESTING)
  file(GLOB CDPR_ROS_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/unit/test_ros_*.cpp)
  foreach(test_source ${CDPR_ROS_TESTS})
    get_filename_component(test_name ${test_source} NAME_WE)
    if(TARGET ${test_name})
      add_dependencies(${test_name} ${${PROJECT_NAME}_EXPORTED_TARGETS})
    endif()
  endforeach()
endif()

file(GLOB CDPR_NODE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/nodes/*.cpp)
foreach(node_source ${CDPR_NODE_SOURCES})
  get_filename_component(node_name ${node_source} NAME_WE)
  add_executable(${node_name} ${node_source})
  target_link_libraries(${node_name} ${CDPR_AREA_LIBS} ${catkin_LIBRARIES} Threads::Threads)
  add_dependencies(${node_name} ${${PROJECT_NAME}_EXPORTED_TARGETS} ${catkin_EXPORTED_TARGETS})
  install(TARGETS ${node_name} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

if(CATKIN_ENABLE_TESTING)
  file(GLOB CDPR_ROSTESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/rostest/*.test)
  foreach(test_file ${CDPR_ROSTESTS})
    get_filename_component(test_name ${test_file} NAME_WE)
    set(test_source ${PROJECT_SOURCE_DIR}/test/rostest/${test_name}.cpp)
    if(EXISTS ${test_source})
      add_rostest_gtest(rostest_${test_name} test/rostest/${test_name}.test ${test_source})
      target_link_libraries(rostest_${test_name} ${CDPR_AREA_LIBS} ${catkin_LIBRARIES}
        ${GTEST_LIBRARIES} Threads::Threads)
      add_dependencies(rostest_${test_name} ${${PROJECT_NAME}_EXPORTED_TARGETS}
        ${catkin_EXPORTED_TARGETS})
      target_compile_definitions(rostest_${test_name} PRIVATE
        CDPR_CONFIG_DIR="${CDPR_CONFIG_DIR}" CDPR_REFERENCE_DIR="${CDPR_REFERENCE_DIR}")
    else()
      add_rostest(test/rostest/${test_name}.test)
    endif()
  endforeach()
endif()

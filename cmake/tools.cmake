# Command-line tools (src/tools/): the pieces they share, each a small static library, and
# the JSON-lines tools. The CAN tools are defined with the CAN layer (can.cmake); they get
# the option parser here.
set(CDPR_TOOLS_DIR ${PROJECT_SOURCE_DIR}/src/tools)

# One JSON-lines loop for every tool that answers requests line by line.
add_library(cdpr_json_lines STATIC ${CDPR_TOOLS_DIR}/json_lines.cpp)
target_include_directories(cdpr_json_lines PUBLIC ${CDPR_TOOLS_DIR})
target_link_libraries(cdpr_json_lines PUBLIC nlohmann_json::nlohmann_json)

# One option parser for every tool (Boost.Program_options, strict values).
add_library(cdpr_tool_options STATIC ${CDPR_TOOLS_DIR}/tool_options.cpp)
target_include_directories(cdpr_tool_options PUBLIC ${CDPR_TOOLS_DIR})
target_link_libraries(cdpr_tool_options PUBLIC Boost::program_options)

# Request handling of cdpr_kinematics and cdpr_plant, shared by the programs and their tests;
# the kinematics one also words the machine's limits for every tool (cdpr_estimate too).
add_library(cdpr_kinematics_requests STATIC ${CDPR_TOOLS_DIR}/kinematics_requests.cpp)
target_link_libraries(cdpr_kinematics_requests PUBLIC cdpr_core cdpr_json_lines)
add_library(cdpr_plant_requests STATIC ${CDPR_TOOLS_DIR}/plant_requests.cpp)
target_link_libraries(cdpr_plant_requests PUBLIC cdpr_sim cdpr_kinematics_requests cdpr_core cdpr_json_lines)

set(CDPR_TOOL_BIN_DIR ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
add_executable(cdpr_kinematics ${CDPR_TOOLS_DIR}/cdpr_kinematics.cpp)
target_link_libraries(cdpr_kinematics cdpr_kinematics_requests cdpr_tool_options)
add_executable(cdpr_plant ${CDPR_TOOLS_DIR}/cdpr_plant.cpp)
target_link_libraries(cdpr_plant cdpr_plant_requests cdpr_tool_options)
add_executable(cdpr_estimate ${CDPR_TOOLS_DIR}/cdpr_estimate.cpp)
target_link_libraries(cdpr_estimate cdpr_estimation cdpr_kinematics_requests cdpr_core
  cdpr_json_lines cdpr_tool_options)
foreach(tool cdpr_kinematics cdpr_plant cdpr_estimate)
  set_target_properties(${tool} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CDPR_TOOL_BIN_DIR})
  install(TARGETS ${tool} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

foreach(tool cdpr_can_hub cdpr_drive_sim cdpr_can_latency)
  if(TARGET ${tool})
    target_link_libraries(${tool} cdpr_tool_options)
  endif()
endforeach()

# Tests of the tools: test/unit/test_tools_*.cpp; they run the programs too.
cdpr_add_unit_tests(tools cdpr_kinematics_requests cdpr_plant_requests cdpr_tool_options)
set(CDPR_TOOL_TESTS test_tools_cli test_core_reference_vectors test_core_kinematics_cli)
foreach(tool_test ${CDPR_TOOL_TESTS})
  if(TARGET ${tool_test})
    target_link_libraries(${tool_test} cdpr_kinematics_requests nlohmann_json::nlohmann_json)
    target_compile_definitions(${tool_test} PRIVATE
      CDPR_TOOL_BIN_DIR="${CDPR_TOOL_BIN_DIR}"
      CDPR_KINEMATICS_CLI="${CDPR_TOOL_BIN_DIR}/cdpr_kinematics")
    add_dependencies(${tool_test} cdpr_kinematics cdpr_plant)
    foreach(tool cdpr_can_hub cdpr_drive_sim cdpr_can_latency)
      if(TARGET ${tool})
        add_dependencies(${tool_test} ${tool})
      endif()
    endforeach()
  endif()
endforeach()

if(TARGET test_estimation_cli)
  target_link_libraries(test_estimation_cli nlohmann_json::nlohmann_json)
  target_compile_definitions(test_estimation_cli PRIVATE
    CDPR_ESTIMATE_CLI="${CDPR_TOOL_BIN_DIR}/cdpr_estimate")
  add_dependencies(test_estimation_cli cdpr_estimate)
endif()

# cdpr_simulate: the lockstep closed loop (cdpr_closed_loop) with a rosbag recorder that uses
# the nodes' message conversions (cdpr_ros); rosbag writes without a master.
# (Debian's rosbag_storageConfig.cmake pulls pluginlib's ament modules: the library is found
# directly, with the include directories of the pluginlib headers that rosbag/bag.h includes.)
find_library(CDPR_ROSBAG_STORAGE_LIBRARY rosbag_storage REQUIRED)
set(CDPR_ROSBAG_INCLUDE_DIRS)
foreach(dep pluginlib class_loader rcpputils rcutils ament_index_cpp)
  if(IS_DIRECTORY /usr/include/${dep})
    list(APPEND CDPR_ROSBAG_INCLUDE_DIRS /usr/include/${dep})
  endif()
endforeach()
add_executable(cdpr_simulate ${CDPR_TOOLS_DIR}/cdpr_simulate.cpp ${CDPR_TOOLS_DIR}/simulate_bag.cpp
  ${CDPR_TOOLS_DIR}/simulate_summary.cpp)
target_include_directories(cdpr_simulate SYSTEM PRIVATE ${CDPR_ROSBAG_INCLUDE_DIRS})
target_link_libraries(cdpr_simulate cdpr_closed_loop cdpr_ros cdpr_tool_options nlohmann_json::nlohmann_json
  ${CDPR_ROSBAG_STORAGE_LIBRARY} ${catkin_LIBRARIES})
add_dependencies(cdpr_simulate ${${PROJECT_NAME}_EXPORTED_TARGETS})
set_target_properties(cdpr_simulate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CDPR_TOOL_BIN_DIR})
install(TARGETS cdpr_simulate RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
if(TARGET test_tools_simulate)
  target_compile_definitions(test_tools_simulate PRIVATE CDPR_TOOL_BIN_DIR="${CDPR_TOOL_BIN_DIR}")
  target_link_libraries(test_tools_simulate nlohmann_json::nlohmann_json)
  add_dependencies(test_tools_simulate cdpr_simulate)
endif()

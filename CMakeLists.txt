cmake_minimum_required(VERSION 3.16)
project(cdpr_printer)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
add_compile_options(-Wall -Wextra)

set(CDPR_ROS_DEPS
  roscpp std_msgs geometry_msgs sensor_msgs nav_msgs visualization_msgs
  diagnostic_msgs std_srvs diagnostic_updater tf2 tf2_ros message_generation)
# catkin writes the environment of the tests (PYTHONPATH included) when it is configured, and
# only lists a devel directory that exists by then: create the one of the generated Python
# messages first, or rostest's Python nodes cannot import them after a first configure.
if(CATKIN_DEVEL_PREFIX)
  file(MAKE_DIRECTORY ${CATKIN_DEVEL_PREFIX}/lib/python3/dist-packages)
else()
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/devel/lib/python3/dist-packages)
endif()
find_package(catkin REQUIRED COMPONENTS ${CDPR_ROS_DEPS})
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)
# libyaml parses configuration files for the yaml-cpp trees the loaders read (yaml_document.h).
find_path(CDPR_LIBYAML_INCLUDE_DIR yaml.h REQUIRED)
find_library(CDPR_LIBYAML_LIBRARY yaml REQUIRED)
find_package(Boost REQUIRED COMPONENTS program_options)
find_package(NLopt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(benchmark QUIET)
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
endif()

# Messages and services: every file in msg/ and srv/.
file(GLOB CDPR_MSG_FILES RELATIVE ${PROJECT_SOURCE_DIR}/msg ${PROJECT_SOURCE_DIR}/msg/*.msg)
file(GLOB CDPR_SRV_FILES RELATIVE ${PROJECT_SOURCE_DIR}/srv ${PROJECT_SOURCE_DIR}/srv/*.srv)
if(CDPR_MSG_FILES)
  add_message_files(DIRECTORY msg FILES ${CDPR_MSG_FILES})
endif()
if(CDPR_SRV_FILES)
  add_service_files(DIRECTORY srv FILES ${CDPR_SRV_FILES})
endif()
if(CDPR_MSG_FILES OR CDPR_SRV_FILES)
  generate_messages(DEPENDENCIES std_msgs geometry_msgs sensor_msgs diagnostic_msgs)
endif()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES cdpr_core cdpr_can cdpr_sim cdpr_estimation cdpr_control cdpr_referee
  CATKIN_DEPENDS roscpp std_msgs geometry_msgs sensor_msgs nav_msgs visualization_msgs
                 diagnostic_msgs std_srvs diagnostic_updater tf2_ros message_runtime
  DEPENDS EIGEN3)

# Where the shipped configs and the shared reference data are, for tools and tests.
set(CDPR_CONFIG_DIR ${PROJECT_SOURCE_DIR}/config)
# The shared reference data sits beside the repository; a copy in test/data serves builds
# from elsewhere (a catkin workspace that links the package).
get_filename_component(CDPR_REAL_SOURCE_DIR ${PROJECT_SOURCE_DIR} REALPATH)
get_filename_component(CDPR_REFERENCE_DIR ${CDPR_REAL_SOURCE_DIR}/../shared/reference ABSOLUTE)
if(NOT EXISTS ${CDPR_REFERENCE_DIR}/kinematics_vectors.jsonl)
  set(CDPR_REFERENCE_DIR ${PROJECT_SOURCE_DIR}/test/data/reference)
endif()

# No directory-wide include path: each library states its own (target_include_directories),
# so that a ROS-free library (core, can, sim, estimation, control, referee, closed_loop) cannot
# see ROS or the generated messages; only cdpr_ros carries them, to the nodes and tools that
# link it. gencpp adds the generated messages' directory to the whole directory: taken back.
# test/python/test_layering.py checks the include lines themselves (Debian's ROS headers live
# in /usr/include, where no include path can hide them).
set_property(DIRECTORY PROPERTY INCLUDE_DIRECTORIES "")
set(CDPR_ROS_INCLUDE_DIRS ${CATKIN_DEVEL_PREFIX}/include ${catkin_INCLUDE_DIRS})

# One fragment per area; each owns its targets and tests.
include(cmake/core.cmake)
include(cmake/can.cmake OPTIONAL)
include(cmake/sim.cmake OPTIONAL)
include(cmake/estimation.cmake)
include(cmake/control.cmake)
include(cmake/referee.cmake)
include(cmake/closed_loop.cmake)
include(cmake/ros.cmake)
include(cmake/tools.cmake)
include(cmake/python.cmake)

install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

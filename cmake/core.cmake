# ROS-free core: configuration, kinematics, estimators, control.
file(GLOB CDPR_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
add_library(cdpr_core ${CDPR_CORE_SOURCES})
target_include_directories(cdpr_core PUBLIC ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIR})
target_include_directories(cdpr_core SYSTEM PRIVATE ${CDPR_LIBYAML_INCLUDE_DIR})
target_link_libraries(cdpr_core PUBLIC yaml-cpp PRIVATE ${CDPR_LIBYAML_LIBRARY})
target_compile_definitions(cdpr_core PRIVATE
  CDPR_PRINTER_CONFIG_DIR="${CDPR_CONFIG_DIR}")

# Unit tests follow one convention so that areas never edit each other's files:
# test/unit/test_<area>_<name>.cpp becomes the gtest `test_<area>_<name>`, linked
# with the libraries given for that area. Tests find the shipped configs and the
# shared reference data through CDPR_CONFIG_DIR and CDPR_REFERENCE_DIR.
function(cdpr_add_unit_tests area)
  if(NOT CATKIN_ENABLE_TESTING)
    return()
  endif()
  file(GLOB tests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/unit/test_${area}_*.cpp)
  foreach(test_source ${tests})
    get_filename_component(test_name ${test_source} NAME_WE)
    catkin_add_gtest(${test_name} ${test_source}
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/test)
    target_link_libraries(${test_name} ${ARGN} ${GTEST_MAIN_LIBRARIES} Threads::Threads)
    target_compile_definitions(${test_name} PRIVATE
      CDPR_CONFIG_DIR="${CDPR_CONFIG_DIR}"
      CDPR_REFERENCE_DIR="${CDPR_REFERENCE_DIR}"
      CDPR_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/test/data")
  endforeach()
endfunction()

cdpr_add_unit_tests(core cdpr_core)

# The interval code of the Kantorovich certificate runs with the FPU rounding upward: the
# compiler must not assume round-to-nearest there (it would fold -(-a*b) into a*b).
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/core/certificate.cpp
  PROPERTIES COMPILE_OPTIONS "-frounding-math")

# Google Benchmark programs: benchmark/<name>.cpp -> executable <name> in the devel bin
# directory (rosrun finds it), linked with the given libraries; skipped without the library.
function(cdpr_add_benchmark name)
  if(NOT TARGET benchmark::benchmark)
    return()
  endif()
  add_executable(${name} ${PROJECT_SOURCE_DIR}/benchmark/${name}.cpp)
  target_link_libraries(${name} ${ARGN} benchmark::benchmark Threads::Threads)
  target_compile_definitions(${name} PRIVATE CDPR_CONFIG_DIR="${CDPR_CONFIG_DIR}")
  set_target_properties(${name} PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
endfunction()

cdpr_add_benchmark(kinematics_benchmark cdpr_core)

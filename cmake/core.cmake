# ROS-free core: configuration, kinematics, estimators, control.
file(GLOB CDPR_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
add_library(cdpr_core ${CDPR_CORE_SOURCES})
target_include_directories(cdpr_core PUBLIC ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIR})
target_link_libraries(cdpr_core PUBLIC yaml-cpp)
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

# ---- Kinematics (issue 2): certificate flags, CLI, request handling, benchmark ----
# The interval code of the Kantorovich certificate runs with the FPU rounding upward: the
# compiler must not assume round-to-nearest there (it would fold -(-a*b) into a*b).
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/core/certificate.cpp
  PROPERTIES COMPILE_OPTIONS "-frounding-math")

# JSON request handling shared by the CLI and its unit test (keeps nlohmann out of core).
add_library(cdpr_kinematics_requests STATIC ${PROJECT_SOURCE_DIR}/src/tools/kinematics_requests.cpp)
target_include_directories(cdpr_kinematics_requests PUBLIC ${PROJECT_SOURCE_DIR}/src/tools)
target_link_libraries(cdpr_kinematics_requests PUBLIC cdpr_core nlohmann_json::nlohmann_json)

add_executable(cdpr_kinematics ${PROJECT_SOURCE_DIR}/src/tools/cdpr_kinematics.cpp)
target_link_libraries(cdpr_kinematics cdpr_kinematics_requests)
set_target_properties(cdpr_kinematics PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS cdpr_kinematics RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

foreach(kin_test test_core_reference_vectors test_core_kinematics_cli)
  if(TARGET ${kin_test})
    target_link_libraries(${kin_test} cdpr_kinematics_requests nlohmann_json::nlohmann_json)
    target_compile_definitions(${kin_test} PRIVATE
      CDPR_KINEMATICS_CLI="${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}/cdpr_kinematics")
    add_dependencies(${kin_test} cdpr_kinematics)
  endif()
endforeach()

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

# ROS-free simulated machine: plant (chain equilibrium, winches, drum), sensors, deposition.
file(GLOB CDPR_SIM_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/sim/*.cpp)
add_library(cdpr_sim ${CDPR_SIM_SOURCES})
target_include_directories(cdpr_sim PUBLIC ${PROJECT_SOURCE_DIR}/include ${EIGEN3_INCLUDE_DIR})
# The simulated CiA 402 drives speak the CAN layer's codec; their runner has a thread.
target_link_libraries(cdpr_sim PUBLIC cdpr_core cdpr_can NLopt::nlopt Threads::Threads)

cdpr_add_unit_tests(sim cdpr_sim cdpr_can cdpr_core)
if(CATKIN_ENABLE_TESTING)
  # Tests reading the reference vectors parse JSON.
  file(GLOB CDPR_SIM_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/unit/test_sim_*.cpp)
  foreach(test_source ${CDPR_SIM_TESTS})
    get_filename_component(test_name ${test_source} NAME_WE)
    if(TARGET ${test_name})
      target_link_libraries(${test_name} nlohmann_json::nlohmann_json)
    endif()
  endforeach()
endif()

cdpr_add_benchmark(sim_benchmark cdpr_sim cdpr_core)
cdpr_add_benchmark(sensors_benchmark cdpr_sim cdpr_core)
cdpr_add_benchmark(machine_benchmark cdpr_sim cdpr_can cdpr_core)

# ROS-free lockstep closed loop: the simulated machine, the CANopen master on an in-process
# bus, the estimators, the controller and the referee in one process (cdpr_simulate, tests).
file(GLOB CDPR_CLOSED_LOOP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/closed_loop/*.cpp)
add_library(cdpr_closed_loop ${CDPR_CLOSED_LOOP_SOURCES})
target_include_directories(cdpr_closed_loop PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(cdpr_closed_loop PUBLIC cdpr_referee cdpr_control cdpr_estimation cdpr_sim cdpr_can cdpr_core)

cdpr_add_unit_tests(closed_loop cdpr_closed_loop)

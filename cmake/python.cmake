# Operator tools in Python (tools/, the shared module in python/cdpr_tools/) and their tests:
# every test/python/test_*.py runs under pytest and writes JUnit XML that run_tests.sh counts.
if(CATKIN_ENABLE_TESTING)
  file(GLOB CDPR_PYTHON_TESTS ${PROJECT_SOURCE_DIR}/test/python/test_*.py)
  foreach(python_test ${CDPR_PYTHON_TESTS})
    get_filename_component(python_test_name ${python_test} NAME_WE)
    catkin_run_tests_target(pytest ${python_test_name} pytest-${python_test_name}.xml
      COMMAND "/usr/bin/python3 -m pytest -q -p no:cacheprovider ${python_test} --junitxml=${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/pytest-${python_test_name}.xml"
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endforeach()
endif()

#!/usr/bin/env bash
# Installs what is missing, builds the package and runs every test (gtest and rostest).
# Prints one line per failure, then "N passed, N failed"; exits non-zero on any failure.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${CDPR_BUILD_DIR:-$top/build}

bash "$top/scripts/build.sh" all tests

rm -rf "$build/test_results"
# Sockets of the virtual CAN buses live in the build tree: two checkouts never share one.
export CDPR_SOCKET_DIR=${CDPR_SOCKET_DIR:-$build}
export ROS_HOME="$build/ros_home"
# Test targets run one at a time: rostests start their own master and simulated buses.
make -C "$build" -j1 -k run_tests > "$build/run_tests.log" 2>&1 || true
grep -E "^\[ *(RUN|OK|FAILED|PASSED) *\]|^\[ROSTEST\]|SUMMARY|\* RESULT" "$build/run_tests.log" | \
  grep -vE "^\[ *(RUN|OK) *\]" | tail -n 60 || true
/usr/bin/python3 "$top/scripts/count_test_results.py" "$build/test_results"

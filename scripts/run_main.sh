#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the whole printer on the
# simulated machine, headless (demo.launch), at most 5x faster than real time (slower on a
# busy computer: the machine clock waits for its consumers). sim_score scores the print
# against the plant's ground truth and prints a summary (with the achieved real-time
# factor); the exit status is 0 when it says PASS. The run fails if machine time stands
# still for stall_timeout (120 s) of wall clock. Extra arguments go to roslaunch
# (e.g. layers:=2 speedup:=10); one that demo.launch does not declare is refused (exit 2).
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${CDPR_BUILD_DIR:-$top/build}
# A misspelt argument (layer:=3) is an error before anything is installed or started.
/usr/bin/python3 "$top/scripts/check_launch_args.py" "$top/launch/demo.launch" "$@" || exit $?

bash "$top/scripts/build.sh"
set +u
# shellcheck disable=SC1091
source "$build/devel/setup.bash"
set -u
# Sockets of the virtual CAN buses live in the build tree: two checkouts never share one.
export CDPR_SOCKET_DIR=${CDPR_SOCKET_DIR:-$build}
export ROS_HOME=${ROS_HOME:-$build/ros_home}
log="$build/main_job.log"
roslaunch cdpr_printer demo.launch "$@" 2>&1 | tee "$log"
grep -q "^result  *PASS" "$log"

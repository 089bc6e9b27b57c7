#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the full ROS graph on the
# simulated machine, headless (can hub, winch_sim, winch_driver, sim_demo), 5x faster than
# real time. sim_demo traces a circle at the printing speed, checks the certified FK against
# the plant's ground truth and prints a summary; the exit status is 0 when it says PASS.
# Extra arguments go to roslaunch (e.g. speedup:=10 laps:=2).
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

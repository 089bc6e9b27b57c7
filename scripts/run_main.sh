#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the kinematics demo
# (IK and certified FK on the reference machine, with a summary).
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${CDPR_BUILD_DIR:-$top/build}

bash "$top/scripts/install_deps.sh"
cmake -S "$top" -B "$build" -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=RelWithDebInfo
make -C "$build" -j"${CDPR_JOBS:-2}"
set +u
# shellcheck disable=SC1091
source "$build/devel/setup.bash"
set -u
exec rosrun cdpr_printer cdpr_kinematics --demo --config "$top/config/geometry/reference.yaml"

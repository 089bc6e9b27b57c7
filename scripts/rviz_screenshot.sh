#!/usr/bin/env bash
# The README's screenshot: rviz (config/cdpr.rviz) on a print of the simulated machine
# (sim.launch rviz:=true), in a virtual X screen of 1440x900, grabbed with ImageMagick's
# `import -window root` once the print has run `wait` seconds of wall clock.
#   scripts/rviz_screenshot.sh [OUTPUT.png] [wait_s] [roslaunch args...]
# Default: doc/rviz.png after 200 s at speedup 3 (SPEEDUP=): rviz renders in software under
# Xvfb and takes a core, so the simulation runs slower than the main job's 5x. Needs the
# built package (scripts/build.sh) and ImageMagick (apt-get install imagemagick); a master of
# its own on a free port.
# BAG=FILE: rviz on a recorded print instead (replay.launch at RATE=5 from START=0 s), for a
# machine too busy to run the simulation at speed; the extra args then go to replay.launch.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${CDPR_BUILD_DIR:-$top/build}
out=$(realpath -m "${1:-$top/doc/rviz.png}")
wait_s=${2:-200}
speedup=${SPEEDUP:-3}
shift $(( $# > 2 ? 2 : $# ))

command -v import >/dev/null || { echo "rviz_screenshot: ImageMagick's import is missing (apt-get install imagemagick)" >&2; exit 1; }
command -v xvfb-run >/dev/null || { echo "rviz_screenshot: xvfb-run is missing (apt-get install xvfb)" >&2; exit 1; }
[ -f "$build/devel/setup.bash" ] || { echo "rviz_screenshot: no build in $build (scripts/build.sh)" >&2; exit 1; }
set +u
# shellcheck disable=SC1091
source "$build/devel/setup.bash"
set -u
export CDPR_SOCKET_DIR=${CDPR_SOCKET_DIR:-$build}
export ROS_HOME=${ROS_HOME:-$build/ros_home}
# A master of our own: never join another run's graph on the default port.
port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI=http://localhost:$port
if [ -n "${BAG:-}" ]; then
  launch=(replay.launch bag:="$(realpath "$BAG")" rate:="${RATE:-5}" start:="${START:-0}")
else
  launch=(sim.launch rviz:=true speedup:="$speedup")
fi
mkdir -p "$(dirname "$out")"
log="$build/rviz_screenshot.log"

# Inside the virtual screen: the print with rviz, the grab, then a clean shutdown (SIGINT).
xvfb-run -a -s "-screen 0 1440x900x24" bash -c '
  set -u
  out=$1 wait_s=$2 log=$3
  shift 3
  roslaunch -p "'"$port"'" cdpr_printer "$@" > "$log" 2>&1 &
  launch=$!
  sleep "$wait_s"
  status=0
  if kill -0 "$launch" 2>/dev/null; then
    import -window root "$out" || status=1
  else
    echo "rviz_screenshot: the launch ended before the grab (see $log)" >&2
    status=1
  fi
  kill -INT "$launch" 2>/dev/null
  wait "$launch" || true
  exit $status
' rviz_screenshot "$out" "$wait_s" "$log" "${launch[@]}" "$@"
echo "rviz_screenshot: $out ($(du -k "$out" | cut -f1) KB)"

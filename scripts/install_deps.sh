#!/usr/bin/env bash
# Installs every Debian 12 package cdpr_printer needs to build, test and run.
# Idempotent and non-interactive; runs apt-get as root, or through sudo.
set -euo pipefail

packages=(
  build-essential cmake git
  catkin ros-base-dev ros-core-dev ros-message-generation ros-message-runtime
  libroscpp-dev rosbash rosout python3-rostest python3-rosunit python3-roslaunch
  python3-rosbag librosbag-dev python3-rospy python3-catkin-pkg python3-rostopic
  python3-std-msgs python3-geometry-msgs python3-sensor-msgs python3-nav-msgs
  python3-visualization-msgs python3-diagnostic-msgs python3-std-srvs python3-rosgraph-msgs
  python3-tf2-ros rviz
  ros-std-msgs ros-geometry-msgs ros-sensor-msgs ros-nav-msgs ros-visualization-msgs
  ros-diagnostic-msgs ros-std-srvs libstd-srvs-dev
  libdiagnostic-updater-dev libtf2-ros-dev libtf2-dev libtf2-geometry-msgs-dev
  liblaser-geometry-dev libnodelet-dev librviz-dev
  libeigen3-dev libyaml-cpp-dev libyaml-dev libboost-dev libboost-program-options-dev
  libnlopt-cxx-dev libpcl-dev libbenchmark-dev libgtest-dev libgmock-dev googletest
  nlohmann-json3-dev
  python3-numpy python3-scipy python3-matplotlib python3-yaml python3-pytest xvfb
  python3-distributed
  python3-aiohttp chromium chromium-driver python3-selenium openssl
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install_deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"

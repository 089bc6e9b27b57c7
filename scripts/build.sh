#!/usr/bin/env bash
# Installs what is missing and builds the package with plain CMake into $CDPR_BUILD_DIR
# (default build/, devel space inside it). Used by run_main.sh and run_tests.sh.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${CDPR_BUILD_DIR:-$top/build}

bash "$top/scripts/install_deps.sh"
launcher=()
# ccache, when installed, lets several checkouts of the tree share compiled objects.
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$top" -B "$build" -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "${launcher[@]}"
make -C "$build" -j"${CDPR_JOBS:-2}" "$@"

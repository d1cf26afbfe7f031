#!/usr/bin/env bash
# Builds an ament_cmake interface package against the venv's ROS prefix and installs it there.
# Usage: tools/build_msgs.sh SRC_DIR BUILD_DIR VENV [INSTALL_PREFIX]
# INSTALL_PREFIX defaults to VENV, where the ROS wheels' bootstrapper already finds libraries and
# site-packages, so importing the messages needs no PYTHONPATH/LD_LIBRARY_PATH.
# On failure it prints the cmake/compiler error lines and exits non-zero.
set -euo pipefail
src="$1"; build="$2"; venv="$3"; prefix="${4:-$3}"
log="$build.log"
rm -rf "$build"
mkdir -p "$build"
# AMENT_PREFIX_PATH/CMAKE_PREFIX_PATH for this build only: the venv is the ROS prefix.
if ! ( cd "$build" \
       && AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv" PATH="$venv/bin:$PATH" \
          cmake "$src" -DCMAKE_INSTALL_PREFIX="$prefix" -DPython3_EXECUTABLE="$venv/bin/python" \
                -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release \
       && AMENT_PREFIX_PATH="$venv" PATH="$venv/bin:$PATH" make -j"$(nproc)" \
       && make install ) >"$log" 2>&1; then
  echo "[build_msgs] the interface build of $src failed; the error:" >&2
  grep -E -A12 'CMake Error|[Ee]rror:|Error [0-9]+|\*\*\*' "$log" | head -n 60 >&2 || tail -n 30 "$log" >&2
  echo "[build_msgs] full log: $log" >&2
  exit 1
fi

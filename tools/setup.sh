#!/usr/bin/env bash
# One-command setup: creates .venv/ in the checkout, installs the pinned stack (ROS 2 Jazzy wheels,
# torch CPU, gymnasium, SB3, scikit-learn, rosbags, mcap), builds msg_defs/feature4irl_msgs into the
# venv's ROS prefix and installs this package in editable mode.
# Re-running it is fast: each stage is skipped when its inputs' hash is unchanged.
set -euo pipefail

# Usage: tools/setup.sh [--extras ray]
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
extras=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --extras) IFS=, read -r -a extras <<<"$2"; shift 2 ;;
    *) echo "[setup] ERROR: unknown argument '$1' (usage: tools/setup.sh [--extras ray])" >&2; exit 2 ;;
  esac
done
venv="$repo/.venv"
py="${PYTHON:-python3}"
log_dir="$repo/build/setup-logs"

say() { printf '[setup] %s\n' "$*" >&2; }
die() { printf '[setup] ERROR: %s\n' "$*" >&2; exit 1; }

# --- what is supported -----------------------------------------------------------------------------
# The ROS 2 Jazzy wheels are cp311 builds and torch==2.13.0 (CPU) is provided for x86_64 only.
arch="$(uname -m)"
[[ "$arch" == "x86_64" ]] || die "unsupported architecture '$arch': feature4irl_ros is tested on x86_64 only (ROS 2 Jazzy cp311 wheels + torch 2.13.0 CPU). Use an x86_64 Linux machine."
[[ "$(uname -s)" == "Linux" ]] || die "unsupported OS '$(uname -s)': Linux x86_64 is required."
command -v "$py" >/dev/null || die "'$py' not found: install CPython 3.11 or set PYTHON=/path/to/python3.11"
pyver="$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
[[ "$pyver" == "3.11" ]] || die "unsupported Python $pyver ($py): the ROS 2 Jazzy wheels need CPython 3.11. Set PYTHON=/path/to/python3.11 and re-run."
command -v cmake >/dev/null || die "cmake not found: install cmake >= 3.22 (apt-get install cmake)"
command -v make >/dev/null || die "make not found: install build-essential"
command -v cc >/dev/null || command -v gcc >/dev/null || die "no C compiler found: install build-essential"

mkdir -p "$log_dir"
hash_of() { cat "$@" | sha256sum | cut -c1-16; }

# --- 1. virtual environment and pinned packages ----------------------------------------------------
if [[ ! -x "$venv/bin/python" ]]; then
  say "creating $venv"
  "$py" -m venv "$venv"
fi
vpy="$venv/bin/python"
install_requirements() {  # install_requirements NAME FILE: pip install -r FILE unless its stamp matches
  local name="$1" file="$2" hash
  hash="$(hash_of "$file" "$repo/requirements/constraints.txt")"
  [[ "$(cat "$venv/.stamp-$name" 2>/dev/null)" == "$hash" ]] && return 1
  say "installing pinned packages of $(basename "$file") (log: $log_dir/pip-$name.log)"
  if ! "$vpy" -m pip install --disable-pip-version-check -r "$file" -c "$repo/requirements/constraints.txt" \
      >"$log_dir/pip-$name.log" 2>&1; then
    tail -n 40 "$log_dir/pip-$name.log" >&2
    die "pip install failed (full log: $log_dir/pip-$name.log)"
  fi
  echo "$hash" >"$venv/.stamp-$name"
}
if install_requirements requirements "$repo/requirements/requirements.txt"; then
  # new ROS wheels bring back the builder's paths and may need a rebuild of the interfaces
  rm -f "$venv/.stamp-cmake-paths" "$venv/.stamp-msgs"
fi
for extra in "${extras[@]}"; do
  [[ -f "$repo/requirements/requirements-$extra.txt" ]] || die "unknown extra '$extra': available are ray"
  install_requirements "extra-$extra" "$repo/requirements/requirements-$extra.txt" || true
done

# --- 2. fix the wheel builder's paths in the exported CMake files ----------------------------------
# The wheels' *__rosidl_generator_py targets name /opt/python/cp311-cp311/... include dirs that do not
# exist here, and CMake's generate step fails on them. Point them at this interpreter and numpy.
if [[ ! -f "$venv/.stamp-cmake-paths" ]]; then
  say "rewriting wheel-builder include paths in $venv/share/**/*.cmake"
  "$vpy" - "$venv" <<'PY'
import pathlib, sys, sysconfig
import numpy
venv = pathlib.Path(sys.argv[1])
py_inc = sysconfig.get_paths()["include"]
np_inc = numpy.get_include()
old_py = "/opt/python/cp311-cp311/include/python3.11"
old_np = "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"
changed = 0
for path in (venv / "share").rglob("*.cmake"):
    text = path.read_text(errors="surrogateescape")
    if "/opt/python/" not in text:
        continue
    new = text.replace(old_np, np_inc).replace(old_py, py_inc)
    if new != text:
        path.write_text(new, errors="surrogateescape")
        changed += 1
print(f"[setup] rewrote {changed} CMake export files", file=sys.stderr)
PY
  touch "$venv/.stamp-cmake-paths"
fi

# --- 3. build the interface package into the venv prefix -------------------------------------------
msgs_src="$repo/msg_defs/feature4irl_msgs"
msgs_hash="$(hash_of "$msgs_src/package.xml" "$msgs_src/CMakeLists.txt" "$msgs_src"/msg/*.msg)"
if [[ "$(cat "$venv/.stamp-msgs" 2>/dev/null)" != "$msgs_hash" ]] \
   || ! "$vpy" -c 'import feature4irl_msgs.msg' >/dev/null 2>&1; then
  say "building feature4irl_msgs (log: $repo/build/feature4irl_msgs.log)"
  bash "$repo/tools/build_msgs.sh" "$msgs_src" "$repo/build/feature4irl_msgs" "$venv" \
    || die "building msg_defs/feature4irl_msgs failed: the cmake/compiler error is above"
  if ! "$vpy" -c 'from feature4irl_msgs.msg import RewardWeights' 2>"$log_dir/msgs-import.log"; then
    cat "$log_dir/msgs-import.log" >&2
    die "feature4irl_msgs built but does not import from $vpy"
  fi
  echo "$msgs_hash" >"$venv/.stamp-msgs"
fi

# --- 4. this package, editable -----------------------------------------------------------------------
pkg_hash="$(hash_of "$repo/setup.py" "$repo/setup.cfg" "$repo/package.xml")"
if [[ "$(cat "$venv/.stamp-package" 2>/dev/null)" != "$pkg_hash" ]] \
   || ! "$vpy" -c 'import feature4irl_ros' >/dev/null 2>&1; then
  say "installing feature4irl_ros (editable)"
  if ! "$vpy" -m pip install --disable-pip-version-check --no-deps --no-build-isolation -e "$repo" \
      >"$log_dir/pip-editable.log" 2>&1; then
    tail -n 30 "$log_dir/pip-editable.log" >&2
    die "editable install of feature4irl_ros failed (full log: $log_dir/pip-editable.log)"
  fi
  echo "$pkg_hash" >"$venv/.stamp-package"
fi
say "ready: $venv (console scripts in $venv/bin)"

#!/usr/bin/env bash
# Builds this repository with colcon the way the README's "Building with colcon" section does, but
# against the venv's ROS 2 wheel prefix (no /opt/ros here), then runs the installed selector on the
# shipped CartPole bag of the install space and the pipeline's expert lookup there.
# Usage: bash tools/check_colcon.sh [WORK_DIR]  (default: build/colcon-check)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-$repo/build/colcon-check}"
bash "$repo/tools/setup.sh" >/dev/null
venv="$repo/.venv"
rm -rf "$work" && mkdir -p "$work/ws/src"
echo "[colcon-check] installing colcon-common-extensions into $work/colcon (not into the venv)" >&2
"$venv/bin/python" -m pip install -q --disable-pip-version-check --target "$work/colcon" \
  colcon-common-extensions==0.3.0 >"$work/pip.log" 2>&1 || { tail -n 20 "$work/pip.log" >&2; exit 1; }
git clone -q "$repo" "$work/ws/src/feature4irl_ros"  # the committed state, as a user would clone it
cd "$work/ws"
export PATH="$venv/bin:$PATH" AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv"
echo "[colcon-check] colcon build (log: $work/build.log)" >&2
if ! PYTHONPATH="$work/colcon" python -m colcon build --base-paths src/feature4irl_ros src/feature4irl_ros/msg_defs \
     --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$venv/bin/python" >"$work/build.log" 2>&1; then
  tail -n 30 "$work/build.log" >&2; exit 1
fi
set +u; source install/local_setup.bash; set -u
python - <<'PY'
import feature4irl_msgs.msg as msgs, feature4irl_ros as pkg
for name, module in (("feature4irl_msgs", msgs), ("feature4irl_ros", pkg)):
    assert "/install/" in module.__file__, f"{name} was not imported from the colcon install space: {module.__file__}"
    print(f"[colcon-check] {name} from {module.__file__}")
PY
python - <<'PY'
# the pipeline's expert lookup and the typestore's .msg files, from the install space (no checkout paths)
import tempfile
from pathlib import Path
from feature4irl_ros.cli.pipeline import resolve_expert
from feature4irl_ros.locate import msg_dir, shipped_dir
policy, sha = resolve_expert("CartPole-v1", Path(tempfile.mkdtemp()), seed=0, progress=False)
for what, path in (("shipped bags", shipped_dir()), ("expert", policy), (".msg files", msg_dir())):
    assert "/install/" in str(path), f"{what} not found in the install space: {path}"
    print(f"[colcon-check] {what}: {path}")
PY
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( $$ % 100 + 101 ))}" ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
selector="install/feature4irl_ros/lib/feature4irl_ros/selector"
"$selector" --ros-args -p bags:="['install/feature4irl_ros/share/feature4irl_ros/bags/CartPole-v1']" >"$work/selector.log" 2>&1 &
pid=$!
for _ in $(seq 120); do grep -q "selected" "$work/selector.log" && break; kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
kill -INT "$pid" 2>/dev/null || true; wait "$pid" || true
grep -q "selected" "$work/selector.log" || { echo "[colcon-check] the installed selector did not select:" >&2; cat "$work/selector.log" >&2; exit 1; }
grep "selected" "$work/selector.log" >&2
echo "[colcon-check] ok: both packages built with colcon; ros2-run path $selector works" >&2

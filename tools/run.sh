#!/usr/bin/env bash
# The main job: sets everything up (tools/setup.sh), then runs `feature4irl pipeline` — record expert
# demonstrations through the ROS graph, select features, MaxEnt IRL, evaluate — on CartPole-v1 by
# default. Arguments go to the pipeline, e.g. `bash tools/run.sh --env Acrobot-v1`.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$repo/tools/setup.sh"
cd "$repo"
exec "$repo/.venv/bin/feature4irl" pipeline "$@"

#!/usr/bin/env bash
# Regenerates the shipped experts (bags/experts/<task>/) and demonstration bags (bags/<task>/) from
# seeds, then rewrites bags/manifest.json and bags/README.md. Run time on the 2-core reference machine
# is recorded in bags/README.md. Pass task ids to regenerate only some: `bash tools/regenerate_shipped.sh CartPole-v1`.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$repo/tools/setup.sh"
cd "$repo"
f4irl="$repo/.venv/bin/feature4irl"
declare -A episodes=([Pendulum-v1]=200 [CartPole-v1]=200 [Acrobot-v1]=100)
tasks=("$@")
[[ ${#tasks[@]} -gt 0 ]] || tasks=(CartPole-v1 Pendulum-v1 Acrobot-v1)
for env in "${tasks[@]}"; do
  [[ -n "${episodes[$env]:-}" ]] || { echo "unknown task $env: choose from ${!episodes[*]}" >&2; exit 2; }
  start=$(date +%s)
  "$f4irl" train-expert --env "$env" --seed 0 --no-progress
  rm -rf "bags/$env"
  "$f4irl" record --env "$env" --episodes "${episodes[$env]}" --seed 0 --out "bags/$env"
  echo "[regenerate] $env took $(( $(date +%s) - start )) s" >&2
done
"$repo/.venv/bin/python" -m feature4irl_ros.shipping

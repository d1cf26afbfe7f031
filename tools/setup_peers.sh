#!/usr/bin/env bash
# Builds .venv-peers/ beside the main venv: imitation 1.0.1 and the pins it needs
# (requirements/requirements-peers.txt; every package pinned in requirements/constraints-peers.txt).
# The main venv and the test suite never import it; the peer
# benchmarks under benchmarks/peers/ run with .venv-peers/bin/python on files exported by
# `feature4irl bag export --format imitation`. Re-running is a no-op when the pins are unchanged.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$repo/.venv-peers"
py="${PYTHON:-python3}"
log="$repo/build/setup-logs/pip-peers.log"
mkdir -p "$(dirname "$log")"
req="$repo/requirements/requirements-peers.txt"
constraints="$repo/requirements/constraints-peers.txt"  # every package of the tested peer install
hash="$(cat "$req" "$constraints" | sha256sum | cut -c1-16)"
[[ -x "$venv/bin/python" ]] || "$py" -m venv "$venv"
if [[ "$(cat "$venv/.stamp" 2>/dev/null)" != "$hash" ]]; then
  echo "[setup-peers] installing $(basename "$req") into $venv (log: $log)" >&2
  if ! "$venv/bin/python" -m pip install --disable-pip-version-check -r "$req" -c "$constraints" >"$log" 2>&1; then
    tail -n 30 "$log" >&2
    echo "[setup-peers] ERROR: pip install failed (full log: $log)" >&2
    exit 1
  fi
  echo "$hash" >"$venv/.stamp"
fi
"$venv/bin/python" -c "import imitation, gymnasium, stable_baselines3; print('[setup-peers] ready: imitation', imitation.__version__, 'gymnasium', gymnasium.__version__, 'sb3', stable_baselines3.__version__)" >&2

#!/usr/bin/env bash
# Regenerates the shipped experts (bags/experts/<task>/) and demonstration bags (bags/<task>/) from
# seeds, then rewrites bags/manifest.json and bags/README.md (run times: bags/README.md).
#   bash tools/regenerate_shipped.sh [TASK ...]           regenerate in place
#   bash tools/regenerate_shipped.sh --check [TASK ...]   regenerate in build/regenerate-check/ and compare
#                                                         every file's SHA-256 with the shipped one (exit 1 if any differs)
# --jobs N runs N tasks side by side (default: the number of CPUs); --record-only keeps the experts.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$repo/tools/setup.sh"
cd "$repo"
exec "$repo/.venv/bin/python" "$repo/tools/shipping.py" regenerate "$@"

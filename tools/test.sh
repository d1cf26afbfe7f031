#!/usr/bin/env bash
# Sets everything up (tools/setup.sh) and runs the checks: ruff, mypy, then pytest.
# Extra arguments go to pytest, e.g. `bash tools/test.sh -m "not slow"` or `-n 2 --dist loadgroup` (parallel workers).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The tests also cover the optional Ray backend, so they install that extra.
bash "$repo/tools/setup.sh" --extras ray
cd "$repo"
vbin="$repo/.venv/bin"
echo "[test] ruff" >&2
"$vbin/ruff" check feature4irl_ros tests benchmarks examples
echo "[test] mypy" >&2
"$vbin/mypy"
# the scripts too (their own top-level modules, so a second run; the pyproject settings still apply)
"$vbin/mypy" benchmarks examples
echo "[test] pytest" >&2
set +e
# One process by default. `-n 2 --dist loadgroup` runs pytest-xdist workers (the xdist_group marks keep
# Ray tests and module fixtures on one worker); docs/architecture.md has its timing and its one flake.
"$vbin/python" -m pytest "$@"
rc=$?
set -e
if [[ $rc -eq 5 ]]; then
  echo "[test] pytest collected no tests: that is a failure here" >&2
  exit 1
fi
exit $rc

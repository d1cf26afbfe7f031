"""Runs benchmark scripts on an earlier commit and on this checkout, back to back on this machine.

    .venv/bin/python benchmarks/against_base.py --base b4af801 bench_bags bench_graph bench_selection

The earlier commit is checked out with ``git worktree`` under ``build/base-<rev>/`` and imported
through ``PYTHONPATH`` with this venv (same interpreter, same packages); each script runs there, then
here. Prints every ``name=value`` line of both runs as ``base.<script>.<name>=...`` and
``head.<script>.<name>=...``, and ``ratio.<script>.<name>=head/base`` for numeric figures.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def figures(output: str) -> dict[str, str]:
    pairs = (line.split("=", 1) for line in output.splitlines() if "=" in line and " " not in line.split("=", 1)[0])
    return {name: value for name, value in pairs}


def run(script: Path, root: Path, args: list[str], env: dict[str, str]) -> dict[str, str]:
    done = subprocess.run([sys.executable, str(script), *args], cwd=root, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{script} in {root} exited {done.returncode}:\n{done.stdout[-3000:]}{done.stderr[-3000:]}")
    return figures(done.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--base", required=True, help="git revision to compare against")
    parser.add_argument("scripts", nargs="+", help="benchmark names under benchmarks/, e.g. bench_bags")
    parser.add_argument("--args", default="", help="extra arguments passed to every script")
    args = parser.parse_args()
    rev = subprocess.run(["git", "rev-parse", "--short", args.base], cwd=REPO, capture_output=True, text=True,
                         check=True).stdout.strip()
    base_root = REPO / "build" / f"base-{rev}"
    if not base_root.exists():
        subprocess.run(["git", "worktree", "add", "--detach", str(base_root), rev], cwd=REPO, check=True,
                       capture_output=True)
    print(f"base={rev}")
    head_rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True)
    print(f"head={head_rev.stdout.strip()}")
    extra = args.args.split()
    for name in args.scripts:
        base_env = {**os.environ, "PYTHONPATH": str(base_root)}
        base = run(base_root / "benchmarks" / f"{name}.py", base_root, extra, base_env)
        head = run(REPO / "benchmarks" / f"{name}.py", REPO, extra, dict(os.environ))
        for label, values in (("base", base), ("head", head)):
            for key, value in values.items():
                print(f"{label}.{name}.{key}={value}")
        for key in sorted(set(base) & set(head)):
            try:
                b, h = float(base[key]), float(head[key])
            except ValueError:
                continue
            if b != 0:
                print(f"ratio.{name}.{key}={h / b:.3f}")


if __name__ == "__main__":
    main()

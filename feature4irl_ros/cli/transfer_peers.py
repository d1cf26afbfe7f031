"""BC, GAIL and AIRL cells of ``feature4irl transfer``: imitation 1.0.1 in the peer venv, by subprocess.

The peer venv (``bash tools/setup_peers.sh``: gymnasium 0.29.1, SB3 2.2.1, numpy < 2) cannot share
the main one, so each cell exports the shipped bag (``bags/export.py``), writes the conditions file
and runs ``benchmarks/peers/run_peers.py`` there::

    <repo>/.venv-peers/bin/python <repo>/benchmarks/peers/run_peers.py --demos F.npz --method M --seed S
        --conditions C.json --retrain-steps B --out R.json

``C.json``: ``{"env_id", "conditions": [Condition.to_dict(), ...]}``; ``R.json``: ``{"env_id", "method",
"seed", "demos", "train": {...}, "conditions": {name: record}, "versions"}``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections import deque
from pathlib import Path
from typing import Any

from feature4irl_ros import locate
from feature4irl_ros.errors import InputError

SETUP = "bash tools/setup_peers.sh"


class PeerVenvMissingError(InputError):
    """BC/GAIL/AIRL were asked for but the peer venv (imitation) is not built."""


def _roots() -> list[Path]:
    roots = [locate.import_root(), locate.work_dir()]
    return [root for i, root in enumerate(roots) if root not in roots[:i]]


def find_peers_python(explicit: str | None = None) -> Path | None:
    """``--peers-python``, ``$FEATURE4IRL_PEERS_PYTHON``, or ``.venv-peers/bin/python`` of the checkout."""
    given = explicit or os.environ.get("FEATURE4IRL_PEERS_PYTHON")
    candidates = [Path(given)] if given else [root / ".venv-peers" / "bin" / "python" for root in _roots()]
    return next((path for path in candidates if path.is_file()), None)


def peers_python(explicit: str | None = None) -> Path:
    """The peer venv's interpreter, or :class:`PeerVenvMissingError` naming the setup command."""
    python = find_peers_python(explicit)
    if python is None:
        where = explicit or " or ".join(str(root / ".venv-peers") for root in _roots())
        raise PeerVenvMissingError(f"bc, gail and airl run in the peer venv, which is missing ({where}): build it with "
                              f"`{SETUP}` (or pass --peers-python PATH), or leave those methods out of --methods")
    return python


def peers_script() -> Path:
    """``benchmarks/peers/run_peers.py`` of the checkout the package runs from."""
    for root in _roots():
        script = root / "benchmarks" / "peers" / "run_peers.py"
        if script.is_file():
            return script
    raise InputError("benchmarks/peers/run_peers.py not found beside the package: the peer methods need a "
                     "source checkout (git clone), not an installed package")


def export_demos(env_id: str, path: Path) -> dict[str, int]:
    """The shipped bag of ``env_id`` in imitation's layout (``feature4irl bag export --format imitation``)."""
    import gymnasium as gym

    from feature4irl_ros.bags.export import export_imitation
    from feature4irl_ros.bags.reader import read_demonstrations
    from feature4irl_ros.cli.experiments import shipped_bag
    from feature4irl_ros.core.tasks import make_env

    env = make_env(env_id)
    discrete = isinstance(env.action_space, gym.spaces.Discrete)
    env.close()
    return export_imitation(read_demonstrations(shipped_bag(env_id)), path, discrete_actions=discrete)


PEER_OPTIONS = {"peer_env_id": "--peer-env", "peer_steps": "--steps", "peer_eval_every": "--eval-every"}


def peer_options(env_id: str) -> list[str]:
    """run_peers.py options from the task table's ``transfer`` entry: ``peer_env_id`` (the id the peer
    venv builds for ``env_id``; its gymnasium 0.29 has no v5 envs), ``peer_steps`` and ``peer_eval_every``
    (GAIL's and AIRL's generator budget and evaluation interval, default 2e5 and 8192 env steps)."""
    from feature4irl_ros.core.tasks import task_settings

    entry = task_settings(env_id).get("transfer", {})
    return [item for key, flag in PEER_OPTIONS.items() if key in entry for item in (flag, str(entry[key]))]


def run_peer(cell_dict: dict[str, Any], out_dir: str, python: str) -> dict[str, Any]:
    """One peer method, one seed, every condition of the cell (a subprocess in the peer venv)."""
    from feature4irl_ros.cli.transfer_cells import Cell, _result

    cell, start = Cell.from_dict(cell_dict), time.perf_counter()
    work = Path(out_dir) / "peers" / cell.name
    work.mkdir(parents=True, exist_ok=True)
    demos, conditions, report = work / "demos.npz", work / "conditions.json", work / "result.json"
    export_demos(cell.env_id, demos)
    conditions.write_text(json.dumps({"env_id": cell.env_id, "conditions": list(cell.conditions)}, indent=1))
    command = [python, str(peers_script()), "--demos", str(demos), "--method", cell.method, "--seed",
               str(cell.seed), "--conditions", str(conditions), "--retrain-steps", str(cell.retrain_steps),
               "--out", str(report), *peer_options(cell.env_id)]
    returncode, tail = run_streaming(command, work / "log.txt", cell.name)
    if returncode != 0 or not report.is_file():
        raise RuntimeError(f"{cell.name}: run_peers.py exited {returncode} (log {work / 'log.txt'}):\n"
                           + "\n".join(tail))
    peer = json.loads(report.read_text())
    return _result(cell, start, dict(peer["conditions"]), train=peer.get("train", {}),
                   peer_versions=peer.get("versions", {}), command=portable_command(command))


def portable_command(command: list[str], root: Path | None = None) -> list[str]:
    """``command`` with absolute paths under ``root`` (default: the working folder) made relative to it,
    so a committed cell does not name the machine's folders."""
    base = (root or Path.cwd()).resolve()
    return [str(Path(arg).relative_to(base)) if Path(arg).is_absolute() and Path(arg).is_relative_to(base)
            else arg for arg in command]


def run_streaming(command: list[str], log: Path, label: str, *, tail_lines: int = 15) -> tuple[int, list[str]]:
    """Runs ``command`` with its output written to ``log`` as it comes and its ``progress`` lines printed on
    stderr as ``[transfer] <label>: ...`` (a peer trains for many minutes); exit code and the last lines.

    The child is killed if this process is interrupted while it runs.
    """
    tail: deque[str] = deque(maxlen=tail_lines)
    with open(log, "w") as handle, subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                                    text=True, bufsize=1) as child:
        try:
            assert child.stdout is not None
            for line in child.stdout:
                handle.write(line)
                handle.flush()
                tail.append(line.rstrip("\n"))
                if line.startswith("progress "):
                    print(f"[transfer] {label}: {line[len('progress '):].rstrip()}", file=sys.stderr, flush=True)
            returncode = child.wait()
        except BaseException:
            child.kill()
            raise
    return returncode, list(tail)
